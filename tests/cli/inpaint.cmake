# mograd train inpaint through the program: a short run on the demo corpus prints both
# losses and the penalty per epoch; an unknown guidance is a usage error.
add_test(NAME cli.inpaint_train COMMAND sh -c
  "set -e; $<TARGET_FILE:mograd> synth --preset demo --out ${cli_dir}/inpaint_demo.h5 > /dev/null
   $<TARGET_FILE:mograd> --threads 1 train inpaint --data ${cli_dir}/inpaint_demo.h5 --out ${cli_dir}/inpaint.h5 --guide visemes --frames 48 --hidden 16 --batch 8 --epochs 2 > ${cli_dir}/inpaint.txt
   grep -q 'loss_g .* loss_d .* gp ' ${cli_dir}/inpaint.txt && test -e ${cli_dir}/inpaint.last.h5")
add_test(NAME cli.inpaint_unknown_guide COMMAND mograd train inpaint --data ${CMAKE_CURRENT_LIST_FILE} --out x.h5 --guide audio)
set_tests_properties(cli.inpaint_unknown_guide PROPERTIES WILL_FAIL TRUE)
