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
   $M --threads 1 train cleaner --data demo.h5 --out c.h5 --epochs 3 --hidden 16 --layers 1 --resume | grep -q 'epoch 3/3'
   test $(wc -l < c.log.csv) -eq 4
   head -n 1 c.log.csv | grep -q '^epoch,seconds,loss,mse,der,dis,val_loss,best$'
   $M eval cleaner --model c.h5 --data demo.h5 --json --no-baselines --drift-minutes 2 --plots plots > eval.json
   grep -q '\"table\": \"4.1\", \"method\": \"raw\", \"mse\": [0-9.e-]*, \"mae\": [0-9.e-]*, \"thesis_mse\": 0.0173' eval.json
   grep -q '\"table\": \"4.2\", \"method\": \"ours_clip\"' eval.json
   grep -q '\"table\": \"fps\", \"method\": \"ours\", \"fps\": 120' eval.json
   grep -q '\"table\": \"4.7\", \"method\": \"full\", \"mse\": [0-9.e-]*, \"mae\": [0-9.e-]*, \"drift\": [0-9.e-]*' eval.json
   grep -q '\"table\": \"claims\", \"method\": \"ours + clip is not worse than ours\", \"holds\": true' eval.json
   grep -q '<polyline' plots/fig4_3_blink.svg && grep -q 'ground truth' plots/fig4_5_smoothing.svg")
set_tests_properties(cli.cleaner_train_resume_eval PROPERTIES TIMEOUT 300)

add_test(NAME cli.cleaner_rejects_bad_input COMMAND sh -c
  "cd ${cleaner_dir}; M=$<TARGET_FILE:mograd>
   if $M eval cleaner --model demo.h5 --data demo.h5 2> err1.txt; then exit 1; fi
   grep -q 'demo.h5' err1.txt && grep -q 'checkpoint' err1.txt || exit 1
   if $M train cleaner --data demo.h5 --out none.h5 --resume 2> err2.txt; then exit 1; fi
   grep -q 'none.last.h5: nothing to resume' err2.txt")
set_tests_properties(cli.cleaner_rejects_bad_input PROPERTIES DEPENDS cli.cleaner_train_resume_eval)
