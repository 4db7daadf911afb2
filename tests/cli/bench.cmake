# `mograd bench` (included by CMakeLists.txt): every workload runs at a tiny size and prints
# its JSON row; sizes a workload does not take, and an unknown workload, are usage errors.
set(bench_row_tail "\\\"median_s\\\": [0-9.e-]*, \\\"frames_per_s\\\": [0-9.e+]*, \\\"params\\\": [0-9]*, \\\"flops\\\": [0-9.e+]*, \\\"gflops_per_s\\\": [0-9.e+-]*")
add_test(NAME cli.bench_json_rows COMMAND sh -c
  "set -e; M=$<TARGET_FILE:mograd>
   for w in cleaner regressor autoencoder inpaint lstm gru conv1d; do
     $M --threads 1 bench $w --batch 2 --frames 16 --repeats 2 --warmup 1 --json |
       grep -q \"^{\\\"name\\\": \\\"$w\\\", \\\"threads\\\": 1, \\\"batch\\\": 2, \\\"frames\\\": 16, ${bench_row_tail}\"
   done
   for w in edit-infer inpaint-infer gemm; do
     $M bench $w --threads 1 --frames 16 --repeats 2 --warmup 1 --json |
       grep -q \"^{\\\"name\\\": \\\"$w\\\", \\\"threads\\\": 1, \\\"batch\\\": 1, \\\"frames\\\": 16, ${bench_row_tail}\"
   done
   $M --threads 1 bench stream --repeats 2 --json | grep -q '\"name\": \"stream\", \"threads\": 1, \"batch\": 1, \"frames\": 1'
   $M bench cleaner --batch 2 --frames 8 --repeats 1 | grep -q '^cleaner: batch 2, 8 frames, 2 LSTM layers, '")
# bench's own --threads and --layers reach the workload: the row says so, and a third layer
# adds its 2·4H(H + H) + 2·4H weights to the cleaner's parameters (H = 128).
add_test(NAME cli.bench_threads_and_layers COMMAND sh -c
  "set -e; M=$<TARGET_FILE:mograd>
   $M --threads 2 bench lstm --threads 1 --batch 2 --frames 4 --repeats 1 --json | grep -q '\"threads\": 1,'
   two=$($M bench cleaner --batch 2 --frames 4 --repeats 1 --json | sed 's/.*\"params\": \\([0-9]*\\).*/\\1/')
   three=$($M bench cleaner --layers 3 --batch 2 --frames 4 --repeats 1 --json | sed 's/.*\"params\": \\([0-9]*\\).*/\\1/')
   test $((three - two)) -eq 132096
   $M bench cleaner --layers 3 --batch 2 --frames 4 --repeats 1 --json | grep -q '\"layers\": 3}$'")
# --cell gru: the cleaner's and the stream's layers are GRU cells (3 gates where the LSTM has
# 4: the 2-layer cleaner step loses a quarter of its cell weights), the rows say so; --cell
# on a workload without recurrent layers is refused before anything is timed.
add_test(NAME cli.bench_gru_cells COMMAND sh -c
  "set -e; M=$<TARGET_FILE:mograd>
   lstm=$($M --threads 1 bench cleaner --batch 2 --frames 4 --repeats 1 --json | sed 's/.*\"params\": \\([0-9]*\\).*/\\1/')
   $M --threads 1 bench cleaner --cell gru --batch 2 --frames 4 --repeats 1 --json > gru_row.json
   grep -q '\"cell\": \"gru\", \"layers\": 2}$' gru_row.json
   gru=$(sed 's/.*\"params\": \\([0-9]*\\).*/\\1/' gru_row.json)
   test $gru -lt $lstm
   $M --threads 1 bench stream --cell gru --repeats 2 | grep -q '^stream: one frame at batch 1, 2 GRU layers, '
   if $M bench regressor --cell gru --repeats 1 2> cell_err.txt > cell_out.txt; then exit 1; fi
   grep -q -- '--cell applies to cleaner' cell_err.txt && test ! -s cell_out.txt")
add_test(NAME cli.bench_unknown_workload COMMAND mograd bench nope)
add_test(NAME cli.bench_batch_on_stream COMMAND mograd bench stream --batch 4 --repeats 1)
add_test(NAME cli.bench_layers_on_regressor COMMAND mograd bench regressor --layers 3 --repeats 1)
set_tests_properties(cli.bench_unknown_workload cli.bench_batch_on_stream cli.bench_layers_on_regressor
                     PROPERTIES WILL_FAIL TRUE)
# A sweep: one row per combination (2 hidden sizes x 2 batches), each carrying its size and
# the GEMM peak timed in the same run, and the SVG drawn beside it; the GRU sweeps --hidden
# too (at H = 16 its parameters are 2·3H·H + 2·3H = 1632, PyTorch's nn.GRU count); --hidden
# on conv1d (a size the layer does not take) is a usage error; --layers stacks LSTM layers
# (each of H = 8 has 4H·2H + 2·4H = 576 parameters).
add_test(NAME cli.bench_sweep COMMAND sh -c
  "set -e; M=$<TARGET_FILE:mograd>; d=$(mktemp -d)
   $M --threads 1 bench lstm --hidden 8,16 --batch 1,2 --frames 4 --repeats 1 --warmup 0 --json --svg $d/l.svg > $d/rows
   test $(grep -c '\"peak_gflops_per_s\": [0-9.e+]*' $d/rows) -eq 4
   grep -q '\"batch\": 2, .*\"hidden\": 16,' $d/rows
   grep -q '\"batch\": 1, .*\"hidden\": 8,' $d/rows
   grep -q '<svg' $d/l.svg && grep -q 'GEMM peak' $d/l.svg
   $M --threads 1 bench lstm --layers 1,2 --hidden 8 --batch 1 --frames 4 --repeats 1 --warmup 0 --json > $d/layers
   grep -q '\"params\": 576, .*\"layers\": 1}' $d/layers && grep -q '\"params\": 1152, .*\"layers\": 2}' $d/layers
   $M --threads 1 bench gru --hidden 8,16 --frames 4 --batch 2 --repeats 1 --warmup 0 --json | grep -q '\"name\": \"gru\".*\"params\": 1632, .*\"hidden\": 16,'
   $M --threads 1 bench conv1d --channels 8 --kernel 3,5 --frames 8 --batch 2 --repeats 1 --warmup 0 | grep -q '% peak'
   ! $M bench conv1d --hidden 8 --repeats 1 2> $d/err
   grep -q 'hidden applies to lstm' $d/err
   rm -r $d")
# bench/compare_builds.py times two builds in turns: the same program on both sides gives a row
# per workload and thread count (edit-infer is the quickest), a time per flop only where the
# work differs (here it cannot), and usage errors for an unknown workload or a missing program.
add_test(NAME cli.compare_builds_times_two_builds COMMAND sh -c
  "set -e; M=$<TARGET_FILE:mograd>; S=${PROJECT_SOURCE_DIR}/bench/compare_builds.py
   out=$(python3 $S --before $M --after $M --workloads edit-infer --threads 1 --rounds 1 2>/dev/null)
   echo \"$out\" | grep -q '^edit-infer/threads:1 .*µs .*µs *[0-9.]*  $'
   python3 $S --before $M --after $M --workloads nope 2>&1 | grep -q 'workloads: unknown nope; expected some of cleaner,'
   python3 $S --before /nonexistent --after $M 2>&1 | grep -q 'before: /nonexistent is not an executable program'")
