#include "layers/op_cases.h"

namespace mograd {

const std::vector<OpCase>& all_op_cases() {
  static const std::vector<OpCase> all = [] {
    std::vector<OpCase> v = op_table();
    for (auto cases : {basic_layer_op_cases(), recurrent_op_cases(), convolutional_op_cases()})
      v.insert(v.end(), cases.begin(), cases.end());
    return v;
  }();
  return all;
}

}  // namespace mograd
