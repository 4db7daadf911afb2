# Chapter 4 through the program (included by CMakeLists.txt): a cleaner trained for two
# epochs on the demo corpus, resumed for a third, evaluated (JSON rows of Tables 4.1/4.2,
# the frame-rate and ablation tables, the claims, Fig. 4.3–4.5 as SVG), and the errors of a
# checkpoint of another kind and of a resume with nothing to resume.
set(cleaner_dir ${CMAKE_CURRENT_BINARY_DIR}/cleaner_work)
file(MAKE_DIRECTORY ${cleaner_dir})
add_test(NAME cli.cleaner_train_resume_eval COMMAND sh -c
  "set -e; cd ${cleaner_dir}; M=$<TARGET_FILE:mograd>; rm -rf c.* plots
   $M synth --preset demo --out demo.h5 > /dev/null
   $M --threads 1 train cleaner --data demo.h5 --out c.h5 --epochs 2 --hidden 16 --layers 1 --quiet
   $M --threads 1 train cleaner --data demo.h5 --out c.h5 --epochs 3 --hidden 16 --layers 1 --resume > resume.txt
   grep -q '^epoch 3/3  [0-9]' resume.txt
   test $(wc -l < c.log.csv) -eq 4
   head -n 1 c.log.csv | grep -q '^epoch,seconds,loss,mse,der,dis,val_loss,best$'
   $M eval cleaner --model c.h5 --data demo.h5 --json --no-baselines --drift-minutes 2 --plots plots > eval.json
   grep -q '\"table\": \"4.1\", \"method\": \"raw\", \"thesis_mse\": 0.0173, \"mse\": [0-9.e-]*, \"mae\": [0-9.e-]*' eval.json
   grep -q '\"table\": \"4.2\", \"method\": \"ours_clip\"' eval.json
   grep -q '\"table\": \"fps\", \"method\": \"ours\", \"fps\": 120' eval.json
   grep -q '\"table\": \"4.7\", \"method\": \"full (evaluated model)\", \"window_s\": 2, \"mse\": [0-9.e-]*, \"mae\": [0-9.e-]*, \"drift\": [0-9.e-]*' eval.json
   grep -q '\"table\": \"claims\", \"method\": \"ours + clip beats every baseline in MSE\", \"holds\": [a-z]*' eval.json
   grep -q '<polyline' plots/fig4_3_blink.svg && grep -q 'ground truth' plots/fig4_5_smoothing.svg")
set_tests_properties(cli.cleaner_train_resume_eval PROPERTIES TIMEOUT 300)

# --cell gru: the cleaner's LSTM cells become GRU cells of the same size, the checkpoint says
# so (cleaner.cell) and holds GRU-shaped weights ([in, 3H]), and eval and clean rebuild it.
add_test(NAME cli.cleaner_trains_gru_cells COMMAND sh -c
  "set -e; cd ${cleaner_dir}; M=$<TARGET_FILE:mograd>
   $M --threads 1 train cleaner --data demo.h5 --out gru.h5 --cell gru --epochs 1 --batches-per-epoch 2 --hidden 16 --quiet
   /usr/bin/python3 -c '
import sys, h5py
with h5py.File(sys.argv[1]) as f:
    cell = f[\"config\"].attrs[\"cleaner.cell\"]
    names = []
    f.visit(names.append)
    w = [f[n].shape for n in names if n.endswith(\"0.w_hh\")]
assert (cell.decode() if isinstance(cell, bytes) else str(cell)) == \"gru\", \"cleaner.cell is \" + repr(cell)
assert w and w[0] == (16, 48), w
' gru.h5
   $M eval cleaner --model gru.h5 --data demo.h5 --json --no-baselines --drift-minutes 0 | grep -q '\"table\": \"4.1\", \"method\": \"ours\"'
   $M clean --model gru.h5 --in demo.h5 --out gru_cleaned.h5 > /dev/null && test -s gru_cleaned.h5")
set_tests_properties(cli.cleaner_trains_gru_cells PROPERTIES DEPENDS cli.cleaner_train_resume_eval)

# Progress: every batch's line in a file stdout is redirected to, one redrawn line on a terminal.
add_test(NAME cli.training_progress_on_a_terminal_and_in_a_file
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/progress_lines.py $<TARGET_FILE:mograd> ${cleaner_dir}/demo.h5 ${cleaner_dir})
set_tests_properties(cli.training_progress_on_a_terminal_and_in_a_file PROPERTIES DEPENDS cli.cleaner_train_resume_eval TIMEOUT 120)

add_test(NAME cli.cleaner_rejects_bad_input COMMAND sh -c
  "cd ${cleaner_dir}; M=$<TARGET_FILE:mograd>
   if $M eval cleaner --model demo.h5 --data demo.h5 2> err1.txt; then exit 1; fi
   grep -q 'demo.h5' err1.txt && grep -q 'checkpoint' err1.txt || exit 1
   if $M train cleaner --data demo.h5 --out none.h5 --resume 2> err2.txt; then exit 1; fi
   grep -q 'none.last.h5: nothing to resume' err2.txt")
set_tests_properties(cli.cleaner_rejects_bad_input PROPERTIES DEPENDS cli.cleaner_train_resume_eval)

# Every claim of eval cleaner can fail: none holds for a cleaner that returns its input (one
# step at a learning rate of 1e-12 leaves the untrained anchored cleaner, which does), for
# the untrained thesis's form (its start passes the input through, plus what its untrained
# cells add), nor for broken ones (one step at a learning rate of 0.03: one of 0.1 already
# makes the loop diverge, and a model that is not finite is never saved), ablations made alike.
add_test(NAME cli.cleaner_claims_fail_for_trivial_models COMMAND sh -c
  "set -e; cd ${cleaner_dir}; M=$<TARGET_FILE:mograd>
   $M synth --preset demo --out trivial_demo.h5 > /dev/null
   for run in 1e-12:anchored 0.03:anchored 1e-12:derivative 0.03:derivative; do
     lr=\${run%%:*} output=\${run#*:} name=\${lr}_\${output}
     for v in full no_loop no_corrective no_loop_no_corrective; do
       $M train cleaner --data trivial_demo.h5 --out trivial_\${v}_\$name.h5 --variant $v --output \$output --epochs 1 \
         --batches-per-epoch 1 --lr \$lr --quiet 2> /dev/null
     done
     $M eval cleaner --model trivial_full_\$name.h5 --data trivial_demo.h5 --json --no-baselines --drift-minutes 2 \
       --ablation trivial_no_loop_\$name.h5 --ablation trivial_no_corrective_\$name.h5 \
       --ablation trivial_no_loop_no_corrective_\$name.h5 > trivial_\$name.json
     /usr/bin/python3 -c '
import json, sys
claims = [r for r in map(json.loads, open(sys.argv[1])) if r.get(\"table\") == \"claims\"]
assert len(claims) >= 7, claims
held = [c[\"method\"] for c in claims if c[\"holds\"]]
assert not held, (sys.argv[1], held)
' trivial_\$name.json
   done")
set_tests_properties(cli.cleaner_claims_fail_for_trivial_models PROPERTIES TIMEOUT 300)

# Fig. 4.7a/b: variants trained at several windows are rows with their window, drawn as
# error against window length; the variants are compared at the window nearest 2 s where all
# four are present (here 1 s: the 2 s point has the full variant only).
add_test(NAME cli.cleaner_window_sweep COMMAND sh -c
  "set -e; cd ${cleaner_dir}; M=$<TARGET_FILE:mograd>; rm -rf sweep; mkdir sweep
   $M synth --preset demo --out sweep/demo.h5 > /dev/null
   for w in 1 2; do
     $M --threads 1 train cleaner --data sweep/demo.h5 --out sweep/full_$w.h5 --window $w --epochs 1 --hidden 16 --layers 1 --quiet 2> /dev/null
   done
   for v in no_loop no_corrective no_loop_no_corrective; do
     $M --threads 1 train cleaner --data sweep/demo.h5 --out sweep/\${v}_1.h5 --variant $v --window 1 --epochs 1 --hidden 16 --layers 1 --quiet 2> /dev/null
   done
   $M eval cleaner --model sweep/full_2.h5 --data sweep/demo.h5 --json --no-baselines --drift-minutes 0 --plots sweep/plots \
     --ablation sweep/full_1.h5 --ablation sweep/full_2.h5 --ablation sweep/no_loop_1.h5 --ablation sweep/no_corrective_1.h5 \
     --ablation sweep/no_loop_no_corrective_1.h5 > sweep/eval.json
   grep -q '\"table\": \"4.7\", \"method\": \"full\", \"window_s\": 1,' sweep/eval.json
   grep -q '\"table\": \"4.7\", \"method\": \"no_loop\", \"window_s\": 1,' sweep/eval.json
   grep -q 'ablations rank as Fig. 4.7.* at 1 s windows' sweep/eval.json
   test $(grep -c '<polyline' sweep/plots/fig4_7_window.svg) -ge 2
   grep -q 'training window' sweep/plots/fig4_7_window.svg")
set_tests_properties(cli.cleaner_window_sweep PROPERTIES TIMEOUT 300)
