#pragma once
// Everything tensor/ offers, in one include.
#include "tensor/conv1d.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_linalg.h"
#include "tensor/ops_reduce.h"
#include "tensor/ops_shape.h"
#include "tensor/parallel.h"
#include "tensor/random.h"
#include "tensor/storage_pool.h"
#include "tensor/tensor.h"
