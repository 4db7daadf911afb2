#pragma once
// What a path that is not a regular file is, for errors that say why it was refused:
// "a FIFO (named pipe)", "a directory", ... (the writers refuse some, `mograd serve` all).
#include <sys/types.h>

namespace mograd {

const char* file_kind(mode_t mode);  // of stat's st_mode; "a regular file" for one

}  // namespace mograd
