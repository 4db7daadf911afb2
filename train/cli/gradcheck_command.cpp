#include "train/cli/gradcheck_command.h"

#include <fmt/format.h>

#include "layers/op_cases.h"
#include "tensor/error.h"
#include "train/cli/json.h"
#include "train/cli/number_checks.h"

namespace mograd {

void add_gradcheck_command(CLI::App& app, GradcheckArgs& args) {
  CLI::App* cmd = app.add_subcommand("gradcheck", "Check every registered op's gradients against finite differences (float64)");
  cmd->add_option("ops", args.ops, "Ops to check (default: all; see the table printed without arguments)");
  cmd->add_flag("--json", args.json, "One JSON object per row: op, order, max_abs_err, max_rel_err, pass");
  cmd->add_option("--max-order", args.max_order, "Highest order to check")->check(integer_in(1, 2));
}

int run_gradcheck(const GradcheckArgs& args) {
  const std::vector<OpCase>& table = all_op_cases();
  std::vector<const OpCase*> ops;
  if (args.ops.empty()) {
    for (const OpCase& op : table) ops.push_back(&op);
  } else {
    for (const std::string& name : args.ops) {
      const OpCase* op = find_op(table, name);
      if (!op) {
        std::vector<std::string> names;
        for (const OpCase& o : table) names.push_back(o.name);
        fail("no op named '{}' is registered; registered ops: {}", name, fmt::join(names, ", "));
      }
      ops.push_back(op);
    }
  }
  if (!args.json) fmt::print("{:<22} {:>5} {:>13} {:>13}  {}\n", "op", "order", "max_abs_err", "max_rel_err", "pass");
  int failures = 0, rows = 0;
  for (const OpCase* op : ops) {
    for (int order = 1; order <= std::min(op->max_order, args.max_order); ++order) {
      GradcheckResult r = check_op(*op, order);
      ++rows;
      failures += !r.pass;
      if (args.json) {
        JsonLine line;
        line.field("op", op->name).field("order", order).field("max_abs_err", r.max_abs_err).field("max_rel_err", r.max_rel_err).field("pass", r.pass);
        if (!r.pass) line.field("detail", r.detail);
        fmt::print("{}\n", line.str());
      } else {
        fmt::print("{:<22} {:>5} {:>13.3e} {:>13.3e}  {}{}\n", op->name, order, r.max_abs_err, r.max_rel_err, r.pass ? "pass" : "FAIL",
                   r.pass ? "" : "  (" + r.detail + ")");
      }
    }
  }
  if (!args.json) fmt::print("{} passed, {} failed\n", rows - failures, failures);
  return failures ? 1 : 0;
}

}  // namespace mograd
