#pragma once
// How many processes `mpirun` (OpenMPI's, or a PMI launcher's) says it started along with
// this one: 0 when it did not start this process.
namespace mograd {

int ranks_launched_by_mpirun();

}  // namespace mograd
