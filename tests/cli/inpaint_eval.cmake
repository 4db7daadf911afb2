# mograd eval inpaint through the program: a tiny GAN trained for two epochs on the demo
# corpus fills 20-frame gaps of 48-frame windows; the JSON has the truth, linear, cubic and
# GAN rows, the inference time and the claims.
add_test(NAME cli.inpaint_eval COMMAND sh -c
  "set -e; $<TARGET_FILE:mograd> synth --preset demo --out ${cli_dir}/inpaint_eval_demo.h5 > /dev/null
   $<TARGET_FILE:mograd> --threads 1 train inpaint --data ${cli_dir}/inpaint_eval_demo.h5 --out ${cli_dir}/inpaint_eval.h5 --guide visemes --frames 48 --hidden 16 --batch 8 --epochs 2 --quiet > /dev/null
   $<TARGET_FILE:mograd> --threads 1 eval inpaint --model ${cli_dir}/inpaint_eval.h5 --data ${cli_dir}/inpaint_eval_demo.h5 --gap 20 --json > ${cli_dir}/inpaint_eval.jsonl
   /usr/bin/python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
methods = {r[\"method\"] for r in rows if r[\"table\"] == \"6.2\"}
assert methods == {\"truth\", \"linear\", \"cubic\", \"gan_visemes\"}, methods
truth = [r for r in rows if r[\"method\"] == \"truth\"][0]
assert truth[\"mse\"] == 0 and abs(truth[\"velocity_ratio\"] - 1) < 1e-9, truth
linear = [r for r in rows if r[\"method\"] == \"linear\"][0]
assert linear[\"acceleration_ratio\"] < 0.2, linear
assert any(r[\"table\"] == \"6.3\" and r[\"seconds\"] > 0 for r in rows)
assert len([r for r in rows if r[\"table\"] == \"claims\"]) == 3
' ${cli_dir}/inpaint_eval.jsonl")
add_test(NAME cli.inpaint_eval_gap_too_long COMMAND sh -c
  "set -e; $<TARGET_FILE:mograd> synth --preset demo --out ${cli_dir}/inpaint_eval_demo2.h5 > /dev/null
   $<TARGET_FILE:mograd> --threads 1 train inpaint --data ${cli_dir}/inpaint_eval_demo2.h5 --out ${cli_dir}/inpaint_eval2.h5 --frames 48 --hidden 8 --batch 8 --epochs 1 --quiet > /dev/null
   if $<TARGET_FILE:mograd> eval inpaint --model ${cli_dir}/inpaint_eval2.h5 --data ${cli_dir}/inpaint_eval_demo2.h5 --gap 46 2> ${cli_dir}/inpaint_eval_err.txt; then exit 1; fi
   grep -q 'does not fit a 48-frame window' ${cli_dir}/inpaint_eval_err.txt")
# A noisy-guided GAN beside a tiny ch. 4 cleaner on the same gaps: the cleaner's row and
# the MSE claim appear.
add_test(NAME cli.inpaint_eval_beside_cleaner COMMAND sh -c
  "set -e; $<TARGET_FILE:mograd> synth --preset demo --out ${cli_dir}/inpaint_eval_demo3.h5 > /dev/null
   $<TARGET_FILE:mograd> --threads 1 train inpaint --data ${cli_dir}/inpaint_eval_demo3.h5 --out ${cli_dir}/inpaint_eval3.h5 --guide noisy --frames 48 --hidden 8 --batch 8 --epochs 1 --quiet > /dev/null
   $<TARGET_FILE:mograd> --threads 1 train cleaner --data ${cli_dir}/inpaint_eval_demo3.h5 --out ${cli_dir}/inpaint_eval_cleaner.h5 --epochs 1 --hidden 16 --layers 1 --quiet > /dev/null
   $<TARGET_FILE:mograd> --threads 1 eval inpaint --model ${cli_dir}/inpaint_eval3.h5 --data ${cli_dir}/inpaint_eval_demo3.h5 --gap 20 --cleaner ${cli_dir}/inpaint_eval_cleaner.h5 --json > ${cli_dir}/inpaint_eval3.jsonl
   grep -q '\"method\": \"cleaner_clip\", \"mse\": [0-9]' ${cli_dir}/inpaint_eval3.jsonl
   grep -q '\"method\": \"noisy-guided GAN MSE within 25' ${cli_dir}/inpaint_eval3.jsonl")
