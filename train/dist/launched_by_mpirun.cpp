#include "train/dist/launched_by_mpirun.h"

#include <algorithm>
#include <cstdlib>

namespace mograd {

int ranks_launched_by_mpirun() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"})
    if (const char* v = std::getenv(name); v && *v) return std::max(1, std::atoi(v));
  return 0;
}

}  // namespace mograd
