# mograd eval inpaint through the program: a tiny GAN trained for two epochs on the demo
# corpus fills 20-frame gaps of 48-frame windows; the JSON has the truth, linear, cubic, GAN
# and linear + real detail rows, the inference time and the claims.
add_test(NAME cli.inpaint_eval COMMAND sh -c
  "set -e; $<TARGET_FILE:mograd> synth --preset demo --out ${cli_dir}/inpaint_eval_demo.h5 > /dev/null
   $<TARGET_FILE:mograd> --threads 1 train inpaint --data ${cli_dir}/inpaint_eval_demo.h5 --out ${cli_dir}/inpaint_eval.h5 --guide visemes --frames 48 --hidden 16 --batch 8 --epochs 2 --quiet > /dev/null
   $<TARGET_FILE:mograd> --threads 1 eval inpaint --model ${cli_dir}/inpaint_eval.h5 --data ${cli_dir}/inpaint_eval_demo.h5 --gap 20 --json > ${cli_dir}/inpaint_eval.jsonl
   /usr/bin/python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
methods = {r[\"method\"] for r in rows if r[\"table\"] == \"gaps\"}
assert methods == {\"truth\", \"linear\", \"cubic\", \"gan_visemes\", \"linear_plus_real_detail\"}, methods
truth = [r for r in rows if r[\"method\"] == \"truth\"][0]
assert truth[\"mse\"] == 0 and abs(truth[\"velocity_ratio\"] - 1) < 1e-9, truth
linear = [r for r in rows if r[\"method\"] == \"linear\"][0]
assert linear[\"acceleration_ratio\"] < 0.2, linear
detail = [r for r in rows if r[\"method\"] == \"linear_plus_real_detail\"][0]
assert detail[\"acceleration_ratio\"] > 0.5 and detail[\"mse\"] > linear[\"mse\"], detail
assert any(r[\"table\"] == \"6.3\" and r[\"seconds\"] > 0 for r in rows)
assert len([r for r in rows if r[\"table\"] == \"claims\"]) == 4
diversity = [r for r in rows if r[\"table\"] == \"diversity\"]
assert len(diversity) == 1 and diversity[0][\"method\"] == \"gan_visemes\", diversity
assert diversity[0][\"draws_difference\"] > 0 and diversity[0][\"truth_from_linear\"] > 0, diversity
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
   grep -q '\"method\": \"cleaner_clip\", \"thesis_mse\": 0.012, \"mse\": [0-9]' ${cli_dir}/inpaint_eval3.jsonl
   grep -q '\"method\": \"noisy-guided GAN MSE within 25' ${cli_dir}/inpaint_eval3.jsonl")
# Tables 6.4 and 6.3: a tiny controls-guided GAN beside tiny ch. 5 models (ours and Holden)
# trained on the same demo corpus. Every method is scored on the same takes, frames and
# channels: ch. 5's per-group numbers equal Table 5.1's (mograd eval regressor). Table 6.3 has
# one row per 20-frame gap within the tolerance, and their mean.
add_test(NAME cli.inpaint_eval_table_6_4 COMMAND sh -c
  "set -e; cd ${cli_dir}; M=$<TARGET_FILE:mograd>
   $M synth --preset demo --out t64_demo.h5 > /dev/null
   $M --threads 1 train inpaint --data t64_demo.h5 --out t64_gan.h5 --guide controls --frames 48 --hidden 8 --batch 8 --epochs 1 --quiet > /dev/null
   $M --threads 1 train regressor --data t64_demo.h5 --out t64_ours.h5 --epochs 1 --widths 8,16 --quiet
   $M --threads 1 train regressor --data t64_demo.h5 --out t64_holden.h5 --baseline holden --epochs 1 --quiet
   $M --threads 1 eval regressor --data t64_demo.h5 --model t64_ours.h5 --holden t64_holden.h5 --json > t64_table51.jsonl
   $M --threads 1 eval inpaint --model t64_gan.h5 --data t64_demo.h5 --gap 20 --editing t64_ours.h5 --holden t64_holden.h5 --json > t64.jsonl
   $M --threads 1 eval inpaint --model t64_gan.h5 --data t64_demo.h5 --gap 20 --editing t64_ours.h5 --holden t64_holden.h5 > t64.txt
   grep -q 'Table 6.4  The whole take erased' t64.txt
   grep -q 'GAN, controls guidance' t64.txt
   grep -q 'Table 6.3  Editing effort' t64.txt
   grep -q 'mean of [0-9]* edits' t64.txt
   /usr/bin/python3 -c '
import json, math, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
t51 = [json.loads(l) for l in open(sys.argv[2])]
t64 = {r[\"method\"]: r for r in rows if r[\"table\"] == \"6.4\"}
assert set(t64) == {\"holden\", \"ours\", \"regressor\", \"mean_pose\", \"gan_controls\", \"gan_controls_all_channels\"}, set(t64)
assert t64[\"holden\"][\"thesis_mse\"] == 0.016 and t64[\"ours\"][\"thesis_mse\"] == 0.018 and t64[\"gan_controls\"][\"thesis_mse\"] == 0.014
for m in (\"holden\", \"ours\", \"regressor\", \"mean_pose\", \"gan_controls\"):
    r = t64[m]
    assert r[\"mse\"] > 0 and math.isfinite(r[\"mse\"]), r
    # The pooled MSE lies between the two compared groups, never outside them.
    assert min(r[\"lower_face\"], r[\"eyelids\"]) - 1e-12 <= r[\"mse\"] <= max(r[\"lower_face\"], r[\"eyelids\"]) + 1e-12, r
    s51 = {x[\"group\"]: x for x in t51 if x[\"table\"] == \"5.1\" and x[\"method\"] == m} if m != \"gan_controls\" else None
    if s51:
        for g in (\"lower_face\", \"eyelids\", \"upper_face\"):
            assert abs(s51[g][\"mse\"] - r[g]) <= 1e-9 * max(1.0, r[g]), (m, g, s51[g], r)
        assert s51[\"lower_face\"][\"frames\"] == r[\"frames\"], (s51, r)
frames = {t64[m][\"frames\"] for m in (\"holden\", \"ours\", \"regressor\", \"gan_controls\")}
channels = {t64[m][\"channels\"] for m in (\"holden\", \"ours\", \"regressor\", \"gan_controls\")}
assert len(frames) == 1 and len(channels) == 1 and 0 < channels.pop() < 34, (frames, channels)
edits = [r for r in rows if r[\"table\"] == \"6.3\" and r[\"sequence\"] != \"mean\"]
mean = [r for r in rows if r[\"table\"] == \"6.3\" and r[\"sequence\"] == \"mean\"]
assert edits and len(mean) == 1 and mean[0][\"edits\"] == len(edits), mean
for r in edits:
    # Every channel needs a key at least, no fit leaves the tolerance, the generator was timed.
    assert r[\"frames\"] == 20 and r[\"bezier_points\"] >= r[\"channels\"] == 34, r
    assert r[\"max_error\"] <= r[\"tolerance\"] + 1e-9 and 0 < r[\"mean_error\"] <= r[\"max_error\"], r
    assert r[\"seconds\"] > 0 and r[\"truth_bezier_points\"] >= 34, r
assert abs(mean[0][\"bezier_points\"] - sum(r[\"bezier_points\"] for r in edits) / len(edits)) < 1e-9, mean
claim = [r for r in rows if r[\"table\"] == \"claims\" and r[\"method\"].startswith(\"Table 6.4\")]
others = min(t64[m][\"mse\"] for m in (\"holden\", \"ours\", \"regressor\", \"mean_pose\"))
assert len(claim) == 1 and claim[0][\"holds\"] == (t64[\"gan_controls\"][\"mse\"] < others), claim
' t64.jsonl t64_table51.jsonl")
# Table 6.4's refusals: a GAN of another guidance, and a ch. 5 model trained on a test subject.
add_test(NAME cli.inpaint_eval_table_6_4_refusals COMMAND sh -c
  "set -e; cd ${cli_dir}; M=$<TARGET_FILE:mograd>
   $M synth --preset demo --out t64r_demo.h5 > /dev/null
   $M --threads 1 train inpaint --data t64r_demo.h5 --out t64r_gan.h5 --guide none --frames 48 --hidden 8 --batch 8 --epochs 1 --quiet > /dev/null
   $M --threads 1 train inpaint --data t64r_demo.h5 --out t64r_ctl.h5 --guide controls --frames 48 --hidden 8 --batch 8 --epochs 1 --quiet > /dev/null
   $M --threads 1 train regressor --data t64r_demo.h5 --out t64r_seen.h5 --holdout none --epochs 1 --widths 8,16 --quiet
   if $M eval inpaint --model t64r_gan.h5 --data t64r_demo.h5 --gap 20 --editing t64r_seen.h5 2> t64r_err1.txt; then exit 1; fi
   grep -q 'needs a GAN trained with --guide controls, this one has none guidance' t64r_err1.txt
   if $M eval inpaint --model t64r_ctl.h5 --data t64r_demo.h5 --gap 20 --editing t64r_seen.h5 2> t64r_err2.txt; then exit 1; fi
   grep -q 't64r_seen.h5: trained on subject' t64r_err2.txt")
