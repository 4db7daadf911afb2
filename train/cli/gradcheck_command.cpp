#include "train/cli/gradcheck_command.h"

#include <cstdio>
#include <fmt/format.h>

#include "layers/op_cases.h"
#include "tensor/error.h"
#include "train/cli/number_checks.h"
#include "train/cli/result_table.h"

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
  // Printed row by row as each check finishes: the second-order checks of the big ops take a while.
  ResultTable results("gradcheck", "Gradients against central finite differences (float64)",
                    {{"op", "op", -22}, {"order", "order", 5}, {"max_abs_err", "max_abs_err", 13, -4},
                     {"max_rel_err", "max_rel_err", 13, -4}, {"pass", ""}, {"detail", ""}, {"", "result", -6}});
  results.id_key("");
  fmt::print("{}", results.render_head(args.json));
  int failures = 0;
  for (const OpCase* op : ops) {
    for (int order = 1; order <= std::min(op->max_order, args.max_order); ++order) {
      const GradcheckResult r = check_op(*op, order);
      failures += !r.pass;
      results.add({op->name, static_cast<long long>(order), r.max_abs_err, r.max_rel_err, r.pass,
                 r.pass ? ResultTable::Cell(ResultTable::Absent{}) : ResultTable::Cell(r.detail),
                 r.pass ? std::string("pass") : "FAIL  (" + r.detail + ")"});
      fmt::print("{}", results.render_row(results.rows() - 1, args.json));
      std::fflush(stdout);
    }
  }
  const std::size_t rows = results.rows();
  if (!args.json) fmt::print("{} passed, {} failed\n", rows - static_cast<std::size_t>(failures), failures);
  return failures ? 1 : 0;
}

}  // namespace mograd
