# Chapter 5 through the program (included by CMakeLists.txt): a tiny editing model trained
# on the demo corpus, its evaluation (JSON rows of Table 5.1 and the claims, Fig. 5.8 and 5.10 as SVG), edits by
# expression and by controls CSV (with the plot of one), and the errors of bad edits (which write nothing).
set(reg_dir ${CMAKE_CURRENT_BINARY_DIR}/regressor_work)
file(MAKE_DIRECTORY ${reg_dir})
add_test(NAME cli.regressor_train COMMAND sh -c
  "set -e; cd ${reg_dir}; rm -rf m.h5 m.runs
   $<TARGET_FILE:mograd> synth --preset demo --out demo.h5 > /dev/null
   $<TARGET_FILE:mograd> train regressor --data demo.h5 --out m.h5 --epochs 2 --widths 8,16 --quiet
   test -e m.runs/lower_face.autoencoder.log.csv")
set_tests_properties(cli.regressor_train PROPERTIES FIXTURES_SETUP regressor_model)

add_test(NAME cli.regressor_eval_and_edit COMMAND sh -c
  "set -e; cd ${reg_dir}; M=$<TARGET_FILE:mograd>
   $M eval regressor --data demo.h5 --model m.h5 --json --svg fig.svg --lip-svg lips.svg > eval.json
   grep -q '\"table\": \"5.1\", \"method\": \"ours\", \"group\": \"lower_face\", \"mse\": [0-9.e-]*, \"thesis_mse\": 0.0082' eval.json
   grep -q '\"table\": \"robustness\", \"method\": \"regressor\", \"scenario\": \"mouth_x2.5\"' eval.json
   grep -q '\"table\": \"claims\", \"method\": \"the regressor alone has the lowest MSE' eval.json
   grep -q '<polyline' fig.svg
   test $(grep -c '<polyline' lips.svg) -eq 9 && grep -q 'ground truth' lips.svg && grep -q 'speech_s04_001' lips.svg
   $M export --in demo.h5 --seq speech_s04_001 --out take.csv > /dev/null
   $M edit --model m.h5 --in take.csv --controls 'mouth_corners*1.3@10:40' --out edited.csv --controls-out c.csv --plot edit.svg > edit.txt
   grep -q 'frames edited' edit.txt && grep -q 'edit.svg: plot of the edit' edit.txt
   # The plot: the two corner controls before, as targeted and as measured after, the range marked in frames.
   grep -q '>10:40<' edit.svg && grep -q 'upper_lip_to_corner_left' edit.svg && grep -q 'upper_lip_to_corner_right' edit.svg
   grep -q 'after (measured)' edit.svg && grep -q '>frame<' edit.svg
   head -n 1 c.csv | grep -q '^frame,inner_lip_vertical,'
   head -n 6 take.csv > short.csv  # a take of 5 frames, far shorter than the 64-frame training window
   $M edit --model m.h5 --in short.csv --controls 'mouth_corners*1.3@1:4' --out short_edited.csv | grep -q '5 frames edited'
   $M edit --model m.h5 --in take.csv --controls 'mouth_corners*1.3@10:40' --whole-take --raw --out whole.csv > /dev/null
   /usr/bin/python3 -c '
import sys
rows = lambda p: [[float(x) for x in l.strip().split(\",\")[1:]] for l in open(p).readlines()[1:]]
take, edited, whole = rows(sys.argv[1]), rows(sys.argv[2]), rows(sys.argv[3])
outside = [t for t in range(len(take)) if t < 10 - 8 or t >= 40 + 8]
assert all(edited[t] == take[t] for t in outside), \"an edit of frames 10:40 changed frames outside 2:48\"
assert any(edited[t] != take[t] for t in range(10, 40)), \"the edit changed nothing inside its range\"
assert all(0 <= v <= 1 for r in edited for v in r), \"an edited weight outside [0, 1]\"
assert any(whole[t] != take[t] for t in outside), \"--whole-take left the frames outside the edit as they were\"
' take.csv edited.csv whole.csv
   $M edit --model m.h5 --in demo.h5 --seq speech_s04_001 --controls c.csv --out edited.h5 > /dev/null
   $M info edited.h5 | grep -q 'sequences  1'")
set_tests_properties(cli.regressor_eval_and_edit PROPERTIES FIXTURES_REQUIRED regressor_model)

add_test(NAME cli.edit_rejects_bad_controls COMMAND sh -c
  "cd ${reg_dir}; M=$<TARGET_FILE:mograd>; rm -f bad_out.csv
   if $M edit --model m.h5 --in demo.h5 --seq speech_s04_001 --controls 'smile*2' --out bad_out.csv 2> err1.txt; then exit 1; fi
   grep -q \"edit 'smile\\*2' at column 1: expected a control\" err1.txt || exit 1
   printf 'frame,eyelid_left\\n0,abc\\n' > bad_controls.csv
   if $M edit --model m.h5 --in demo.h5 --seq speech_s04_001 --controls bad_controls.csv --out bad_out.csv 2> err2.txt; then exit 1; fi
   grep -q \"bad_controls.csv:2: column 2 ('eyelid_left') is 'abc', expected a number\" err2.txt && test ! -e bad_out.csv")
set_tests_properties(cli.edit_rejects_bad_controls PROPERTIES FIXTURES_REQUIRED regressor_model)

# `edit` writes a CSV in its input's layout: a Live Link Face take stays one (no --layout),
# with the columns the rig does not animate (head and eye rotations, other blendshapes) kept.
add_test(NAME cli.edit_keeps_the_input_layout COMMAND sh -c
  "set -e; cd ${reg_dir}; M=$<TARGET_FILE:mograd>
   $M export --in demo.h5 --seq speech_s04_001 --layout llf --out llf_take.csv > /dev/null
   /usr/bin/python3 -c '
import sys
lines = open(sys.argv[1]).read().splitlines()
head = lines[0].split(\",\")
yaw = head.index(\"HeadYaw\")
out = [lines[0]] + [\",\".join(c if i != yaw else str(0.01 * (t + 1)) for i, c in enumerate(l.split(\",\"))) for t, l in enumerate(lines[1:])]
open(sys.argv[1], \"w\").write(\"\\n\".join(out) + \"\\n\")
' llf_take.csv
   $M edit --model m.h5 --in llf_take.csv --controls 'mouth_corners*1.3@10:40' --out llf_edited.csv > /dev/null
   /usr/bin/python3 -c '
import sys
take, edited = (open(p).read().splitlines() for p in sys.argv[1:3])
head = edited[0].split(\",\")
assert head == take[0].split(\",\"), \"the header changed: \" + edited[0][:80]
assert head[0] == \"Timecode\", \"not a Live Link Face CSV\"
yaw = head.index(\"HeadYaw\")
got = [float(l.split(\",\")[yaw]) for l in edited[1:]]
assert all(abs(g - 0.01 * (t + 1)) < 1e-6 for t, g in enumerate(got)), \"HeadYaw was not kept\"
' llf_take.csv llf_edited.csv")
set_tests_properties(cli.edit_keeps_the_input_layout PROPERTIES FIXTURES_REQUIRED regressor_model)

# Leave-one-subject-out: both systems trained per fold; Table 5.1 fold by fold (three distinct
# held-out subjects) and as mean and std over the folds.
add_test(NAME cli.regressor_loso COMMAND sh -c
  "set -e; cd ${reg_dir}; M=$<TARGET_FILE:mograd>
   $M --threads 1 eval regressor --data demo.h5 --loso 3 --epochs 1 --widths 8,16 --work loso --json > loso.json
   /usr/bin/python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
folds = [r for r in rows if r[\"table\"] == \"5.1-fold\"]
spread = [r for r in rows if r[\"table\"] == \"5.1-loso\"]
assert len({r[\"subject\"] for r in folds}) == 3, \"expected 3 held-out subjects, got \" + str({r[\"subject\"] for r in folds})
assert {r[\"method\"] for r in spread} == {\"regressor\", \"ours\", \"holden\", \"mean_pose\"}, spread
for r in spread:
    mse = [f[\"mse\"] for f in folds if f[\"method\"] == r[\"method\"] and f[\"group\"] == r[\"group\"]]
    assert r[\"folds\"] == 3 and abs(r[\"mse_mean\"] - sum(mse) / 3) < 1e-6 * max(1, r[\"mse_mean\"]), (r, mse)
    assert r[\"mse_std\"] > 0, r
' loso.json
   test -e loso/$(/usr/bin/python3 -c 'import json,sys; print(next(json.loads(l)[\"subject\"] for l in open(sys.argv[1]) if \"5.1-fold\" in l))' loso.json)_holden.h5")
set_tests_properties(cli.regressor_loso PROPERTIES FIXTURES_REQUIRED regressor_model TIMEOUT 600)  # six trainings, under the sanitizer too
