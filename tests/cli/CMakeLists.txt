# The `mograd` program as users call it.
add_test(NAME cli.gradcheck_all COMMAND mograd gradcheck)
set_tests_properties(cli.gradcheck_all PROPERTIES PASS_REGULAR_EXPRESSION "[0-9]+ passed, 0 failed")

add_test(NAME cli.gradcheck_json COMMAND mograd gradcheck --json conv1d leaky_relu)
set_tests_properties(cli.gradcheck_json PROPERTIES PASS_REGULAR_EXPRESSION
  "\\{\"op\": \"conv1d\", \"order\": 1, \"max_abs_err\": [0-9.e-]+, \"max_rel_err\": [0-9.e-]+, \"pass\": true\\}")

add_test(NAME cli.gradcheck_unknown_op COMMAND mograd gradcheck no_such_op)
set_tests_properties(cli.gradcheck_unknown_op PROPERTIES WILL_FAIL TRUE)

add_test(NAME cli.bad_thread_count COMMAND ${CMAKE_COMMAND} -E env MOGRAD_THREADS=zero $<TARGET_FILE:mograd> gradcheck add)
set_tests_properties(cli.bad_thread_count PROPERTIES WILL_FAIL TRUE)

# What this build runs: the -march it was built with (the build's own CMake setting), every
# feature as used / present / absent, and a path per hot product; a dataset is not needed.
add_test(NAME cli.info_cpu COMMAND sh -c
  "set -e; M=$<TARGET_FILE:mograd>
   $M info --cpu | grep -q '^build   -march=${MOGRAD_ARCH}$'
   $M info --cpu | grep -Eq '^  avx2 +(used by this build|present, not used by this build|absent)$'
   $M info --cpu | grep -Eq '^  LSTM and conv1d products +register tile of [0-9] rows x [0-9] packets'
   $M info --cpu | grep -Eq '^  streamed cleaner, --bf16 +(AVX512_BF16 dot products|widened to float32 on load)$'
   $M info --cpu --json | grep -q '\"arch\": \"${MOGRAD_ARCH}\"'
   ! $M info 2> /dev/null")
# --version names the commit the binary was built from (taken at build time, so a copied
# binary run from anywhere still says it): the source tree's HEAD, or "unknown" outside git.
add_test(NAME cli.version_names_the_commit COMMAND sh -c
  "set -e; cd /; v=$($<TARGET_FILE:mograd> --version)
   head=$(git -C '${PROJECT_SOURCE_DIR}' rev-parse --short HEAD 2> /dev/null || echo unknown)
   echo \"$v\" | grep -Eq \"^mograd ${PROJECT_VERSION}, commit $head( \\(with uncommitted changes\\))?$\" || { echo \"got: $v; HEAD: $head\"; exit 1; }")
# A Live Link Face take through import, info and export; a ragged CSV fails and writes nothing.
set(csv_dir ${PROJECT_SOURCE_DIR}/tests/train/data/csv)
set(cli_dir ${CMAKE_CURRENT_BINARY_DIR}/cli_work)
file(MAKE_DIRECTORY ${cli_dir})
add_test(NAME cli.import_info_export COMMAND sh -c
  "set -e; rm -f ${cli_dir}/take.h5 ${cli_dir}/take.csv
   $<TARGET_FILE:mograd> import --csv ${csv_dir}/llf_60fps.csv --out ${cli_dir}/take.h5 --subject s1
   $<TARGET_FILE:mograd> info ${cli_dir}/take.h5 | grep -q 'channels   34'
   $<TARGET_FILE:mograd> info --json ${cli_dir}/take.h5 | grep -q '\"frames\": 9'
   $<TARGET_FILE:mograd> export --in ${cli_dir}/take.h5 --seq llf_60fps --out ${cli_dir}/take.csv --layout llf
   head -n 1 ${cli_dir}/take.csv | grep -q '^Timecode,BlendshapeCount,EyeBlinkLeft'")
add_test(NAME cli.import_rejects_a_ragged_csv COMMAND sh -c
  "rm -f ${cli_dir}/bad.h5
   if $<TARGET_FILE:mograd> import --csv ${csv_dir}/ragged.csv --out ${cli_dir}/bad.h5 2> ${cli_dir}/err.txt; then exit 1; fi
   grep -q 'ragged.csv:3' ${cli_dir}/err.txt && test ! -e ${cli_dir}/bad.h5")
add_test(NAME cli.plot_a_take COMMAND sh -c
  "set -e; $<TARGET_FILE:mograd> import --csv ${csv_dir}/llf_60fps.csv --out ${cli_dir}/plot.h5
   $<TARGET_FILE:mograd> plot ${cli_dir}/plot.h5 --seq llf_60fps --channels jawOpen,eyeblinkleft --out ${cli_dir}/take.svg
   grep -q '<polyline' ${cli_dir}/take.svg && grep -q 'jawOpen' ${cli_dir}/take.svg")

# The thesis-sized corpus is fit for purpose: smoothing removes under a quarter of the
# tracking error, noisy blinks lose depth, and bilabials close in clean (mograd info --stats
# --json); its test split's Table 4.1 rows (eval cleaner) are the thesis's in size and order.
add_test(NAME cli.thesis_corpus_is_fit_for_purpose COMMAND sh -c
  "set -e; $<TARGET_FILE:mograd> synth --preset thesis --out ${cli_dir}/thesis.h5 > /dev/null
   $<TARGET_FILE:mograd> info --stats --json ${cli_dir}/thesis.h5 | /usr/bin/python3 -c '
import json, sys
s = [r for r in map(json.loads, sys.stdin) if r.get(\"stats\") == \"corpus\"][0]
assert s[\"best_smoothing_mse\"] > 0.75 * s[\"noisy_mse\"], s
assert s[\"blink_depth_noisy\"] < 0.8 * s[\"blink_depth_clean\"], s
assert 10 <= s[\"blinks_per_minute\"] <= 25, s
assert s[\"bilabial_closure_clean\"] > 0.9 and s[\"bilabial_closure_noisy\"] < s[\"bilabial_closure_clean\"], s
'
   $<TARGET_FILE:mograd> train cleaner --data ${cli_dir}/thesis.h5 --out ${cli_dir}/thesis_cleaner.h5 --epochs 1 --batches-per-epoch 1 --quiet
   $<TARGET_FILE:mograd> eval cleaner --model ${cli_dir}/thesis_cleaner.h5 --data ${cli_dir}/thesis.h5 --drift-minutes 0 --no-baselines --json | /usr/bin/python3 -c '
import json, sys
t = {r[\"method\"]: r[\"mse\"] for r in map(json.loads, sys.stdin) if r.get(\"table\") == \"4.1\"}
# The tracker model reproduces Table 4.1 (docs/tracker-models.md): raw 0.0173 within 15 %,
# the Gaussian smoothings and exp 0.8 gaining 0-5 %, sigma 5 the most.
assert abs(t[\"raw\"] / 0.0173 - 1) < 0.15, t
for m in (\"exp_0.8\", \"gauss_1\", \"gauss_5\"):
    assert 0.95 * t[\"raw\"] < t[m] < t[\"raw\"], (m, t)
assert t[\"gauss_5\"] < t[\"gauss_1\"] < t[\"exp_0.8\"], t
'")

# mograd clean --stream as a live filter: equals the whole-file output, passes unknown
# columns through byte for byte, flushes per row (FIFOs), and fails clearly on bad rows.
add_test(NAME cli.clean_stream COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/clean_stream.sh $<TARGET_FILE:mograd>
         ${cli_dir}/clean_stream ${csv_dir})
set_tests_properties(cli.clean_stream PROPERTIES TIMEOUT 300)
include(${CMAKE_CURRENT_SOURCE_DIR}/regressor.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/cleaner.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/inpaint.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/inpaint_command.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/inpaint_eval.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/bench.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/repro.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/reliability.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/plot_log.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/scale.cmake)

# mograd eval corpus: a corpus against captures of its own takes (CSV and dataset), table,
# JSON and figure; captures that match no channel or hold still are refused by name.
add_test(NAME cli.eval_corpus COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/eval_corpus.sh $<TARGET_FILE:mograd> ${cli_dir}/eval_corpus)
set_tests_properties(cli.eval_corpus PROPERTIES TIMEOUT 300)

# mograd synth --from: a user's take as the clean track, the tracker model's reading as noisy.
add_test(NAME cli.synth_from_takes COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/synth_from.sh $<TARGET_FILE:mograd> ${cli_dir}/synth_from)

# train cleaner says loudly when its best model is worse than the raw input (a learning rate
# of 1 for one batch), and prints the raw input's validation MSE beside the model's.
add_test(NAME cli.train_cleaner_reports_worse_than_raw COMMAND sh -c
  "set -e; cd ${cli_dir} && $<TARGET_FILE:mograd> synth --preset demo --out worse_demo.h5 > /dev/null
   $<TARGET_FILE:mograd> train cleaner --data worse_demo.h5 --out worse.h5 --epochs 1 --batches-per-epoch 1 --lr 1 > worse.out 2> worse.err
   grep -q 'WORSE than the raw input' worse.err && grep -q \"(raw input \" worse.out && grep -q \"the raw input's\" worse.out
   $<TARGET_FILE:mograd> train cleaner --data worse_demo.h5 --out better.h5 --epochs 3 > better.out 2> better.err
   ! grep -q 'WORSE' better.err")

# train inpaint likewise against linear interpolation on the same validation masks (the
# thesis's whole fill after one batch at a learning rate of 1).
add_test(NAME cli.train_inpaint_reports_worse_than_linear COMMAND sh -c
  "set -e; cd ${cli_dir} && $<TARGET_FILE:mograd> synth --preset demo --out worse_gan_demo.h5 > /dev/null
   $<TARGET_FILE:mograd> train inpaint --data worse_gan_demo.h5 --out worse_gan.h5 --fill whole --epochs 1 --lr 1 --hidden 8 > worse_gan.out 2> worse_gan.err
   grep -q 'WORSE than linear interpolation' worse_gan.err && grep -q '(linear interpolation ' worse_gan.out
   grep -q \"best epoch 1 of 1 by error+velocity (validation MSE over erased frames .*; linear interpolation's \" worse_gan.out")

# Numeric options refuse NaN, infinities and text, and say the range as a person writes it.
add_test(NAME cli.numeric_options_say_what_they_expect COMMAND sh -c
  "cd ${cli_dir}; M=$<TARGET_FILE:mograd>
   expect() { if \"$@\" > /dev/null 2> num_err.txt; then echo \"accepted: $*\"; exit 1; fi; }
   expect $M --threads abc info --cpu; grep -qx -- \"mograd: error: info: --threads: expected an integer in \\[1, 1024\\], got 'abc'\" num_err.txt || exit 1
   expect $M train cleaner --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --window nan; grep -q -- \"--window: expected a number > 0, got 'nan'\" num_err.txt || exit 1
   expect $M train cleaner --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --clip-grad inf; grep -q -- \"--clip-grad: expected a number >= 0, got 'inf'\" num_err.txt || exit 1
   expect $M train cleaner --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --dropout 1.5; grep -q -- \"--dropout: expected a number in \\[0, 0.95\\], got '1.5'\" num_err.txt || exit 1
   expect $M train inpaint --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --minutes -1; grep -q -- \"--minutes: expected a number > 0, got '-1'\" num_err.txt || exit 1
   expect $M train cleaner --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --w-der nan; grep -q -- \"--w-der: expected a number >= 0, got 'nan'\" num_err.txt || exit 1
   expect $M train cleaner --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --w-dis -1; grep -q -- \"--w-dis: expected a number >= 0, got '-1'\" num_err.txt || exit 1
   expect $M train cleaner --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --alpha-dis inf; grep -q -- \"--alpha-dis: expected a number >= 0, got 'inf'\" num_err.txt || exit 1
   expect $M train cleaner --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --patience -1; grep -q -- \"--patience: expected an integer >= 0, got '-1'\" num_err.txt || exit 1
   expect $M train cleaner --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --patience nan; grep -q -- \"--patience: expected an integer >= 0, got 'nan'\" num_err.txt || exit 1
   expect $M train cleaner --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --batches-per-epoch -3; grep -q -- \"--batches-per-epoch: expected an integer >= 0, got '-3'\" num_err.txt || exit 1
   expect $M train cleaner --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --seed abc; grep -q -- \"--seed: expected an integer >= 0, got 'abc'\" num_err.txt || exit 1
   expect $M train cleaner --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --epochs 2.5; grep -q -- \"--epochs: expected an integer >= 1, got '2.5'\" num_err.txt || exit 1
   expect $M train inpaint --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --alpha-gt nan; grep -q -- \"--alpha-gt: expected a number >= 0, got 'nan'\" num_err.txt || exit 1
   expect $M train inpaint --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --w-adv -0.5; grep -q -- \"--w-adv: expected a number >= 0, got '-0.5'\" num_err.txt || exit 1
   expect $M train inpaint --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --w-feat inf; grep -q -- \"--w-feat: expected a number >= 0, got 'inf'\" num_err.txt || exit 1
   expect $M train inpaint --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --w-dis nan; grep -q -- \"--w-dis: expected a number >= 0, got 'nan'\" num_err.txt || exit 1
   expect $M train inpaint --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --w-gp -10; grep -q -- \"--w-gp: expected a number >= 0, got '-10'\" num_err.txt || exit 1
   expect $M train inpaint --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --patience -1; grep -q -- \"--patience: expected an integer >= 0, got '-1'\" num_err.txt || exit 1
   expect $M train inpaint --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --chunks 0; grep -q -- \"--chunks: expected an integer in \\[1, 1024\\], got '0'\" num_err.txt || exit 1
   expect $M train regressor --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --patience nan; grep -q -- \"--patience: expected an integer >= 0, got 'nan'\" num_err.txt || exit 1
   expect $M train regressor --data ${CMAKE_CURRENT_LIST_FILE} --out y.h5 --seed -1; grep -q -- \"--seed: expected an integer >= 0, got '-1'\" num_err.txt || exit 1
   expect $M synth --out y.h5 --seed abc; grep -q -- \"--seed: expected an integer >= 0, got 'abc'\" num_err.txt || exit 1
   ! grep -q 1797693 num_err.txt")

# One grammar for inputs: every command reads its take with --in, a CSV as well as a dataset,
# and --seq may be left out when there is one sequence to pick (a CSV, a one-take dataset).
add_test(NAME cli.inputs_are_in_and_csv_everywhere COMMAND sh -c
  "set -e; cd ${cli_dir}; M=$<TARGET_FILE:mograd>
   $M synth --preset demo --out in_demo.h5 > /dev/null
   $M export --in in_demo.h5 --seq speech_s04_001 --layout llf --out in_take.csv > /dev/null
   $M info --in in_take.csv | grep -q 'sequences  1'
   $M info --in in_demo.h5 --sequences > in_info.txt
   grep -q '^  speech_s04_001 .* speech .* yes *yes$' in_info.txt
   test $(grep -c '^  [a-z]*_[a-z0-9]*_[0-9]* ' in_info.txt) = $(sed -n 's/^  sequences  \\([0-9]*\\).*/\\1/p' in_info.txt)
   $M plot --in in_take.csv --channels jawOpen,eyeBlinkLeft --out in_take.svg | grep -q '2 panels'
   $M import --in in_take.csv --out in_take.h5 2> /dev/null | grep -q \"sequence 'in_take'\"
   $M export --in in_take.h5 --out in_back.csv > /dev/null
   $M export --in in_take.csv --layout plain --out in_plain.csv > /dev/null
   head -n 1 in_plain.csv | grep -q '^time,'
   if $M export --in in_demo.h5 --out in_none.csv 2> in_err.txt; then exit 1; fi
   grep -q 'sequences; choose one with --seq: perf_' in_err.txt")

# The README's tutorial runs as written (its trainings cut to one epoch).
add_test(NAME cli.readme_tutorial_runs
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/readme_tutorial.py ${PROJECT_SOURCE_DIR}/README.md
                 $<TARGET_FILE:mograd> ${cli_dir}/readme_tutorial)
set_tests_properties(cli.readme_tutorial_runs PROPERTIES TIMEOUT 600)
