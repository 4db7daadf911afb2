# mograd train inpaint through the program: a short run on the demo corpus prints both
# losses and the penalty per epoch; an unknown guidance is a usage error.
add_test(NAME cli.inpaint_train COMMAND sh -c
  "set -e; $<TARGET_FILE:mograd> synth --preset demo --out ${cli_dir}/inpaint_demo.h5 > /dev/null
   $<TARGET_FILE:mograd> --threads 1 train inpaint --data ${cli_dir}/inpaint_demo.h5 --out ${cli_dir}/inpaint.h5 --guide visemes --frames 48 --hidden 16 --batch 8 --epochs 2 > ${cli_dir}/inpaint.txt
   grep -q 'loss_g .* loss_d .* gp ' ${cli_dir}/inpaint.txt && test -e ${cli_dir}/inpaint.last.h5")
# Short takes are used, not refused: on seed 41 every validation sentence is shorter than the
# GAN's 200-frame window (124-185 frames), so it trains, validates and is scored on padded
# windows; three of the five test sentences are short too, and each is scored.
add_test(NAME cli.inpaint_trains_on_short_takes COMMAND sh -c
  "set -e; M=$<TARGET_FILE:mograd>; cd ${cli_dir}
   $M synth --preset demo --seed 41 --out short_takes.h5 > /dev/null
   $M --threads 1 train inpaint --data short_takes.h5 --guide none --epochs 2 --out short_takes_gan.h5 > short_takes.txt
   grep -q '11 training windows, 5 validation windows of 200 frames' short_takes.txt
   $M eval inpaint --model short_takes_gan.h5 --data short_takes.h5 > short_takes_eval.txt
   grep -q '(5 in 5 windows of 200 frames, 5 test sequences' short_takes_eval.txt
   $M eval inpaint --model short_takes_gan.h5 --data short_takes.h5 --gaps-per-window 3 > short_takes_eval3.txt
   grep -q '(15 in 5 windows of 200 frames, 5 test sequences' short_takes_eval3.txt")
# The cleaner's row reads the gaps of the short takes' padded windows from its whole-take output.
add_test(NAME cli.inpaint_eval_short_takes_beside_cleaner COMMAND sh -c
  "set -e; M=$<TARGET_FILE:mograd>; cd ${cli_dir}
   $M synth --preset demo --seed 41 --out short_takes2.h5 > /dev/null
   $M --threads 1 train inpaint --data short_takes2.h5 --guide noisy --hidden 8 --epochs 1 --quiet --out short_takes_noisy.h5 > /dev/null
   $M --threads 1 train cleaner --data short_takes2.h5 --epochs 1 --batches-per-epoch 1 --hidden 16 --layers 1 --quiet --out short_takes_cleaner.h5 > /dev/null
   $M eval inpaint --model short_takes_noisy.h5 --data short_takes2.h5 --cleaner short_takes_cleaner.h5 > short_takes_cleaner.txt
   grep -q 'Ch. 4 cleaner + Clip' short_takes_cleaner.txt && grep -q '(5 in 5 windows of 200 frames' short_takes_cleaner.txt")
add_test(NAME cli.inpaint_unknown_guide COMMAND mograd train inpaint --data ${CMAKE_CURRENT_LIST_FILE} --out x.h5 --guide audio)
set_tests_properties(cli.inpaint_unknown_guide PROPERTIES WILL_FAIL TRUE)

# A stopped GAN training resumed gives the bits of the run that was never stopped: weights,
# both optimizers, the generator state and the log (tests/dist/same_training.py).
add_test(NAME cli.inpaint_resume_continues_the_straight_run COMMAND sh -c
  "set -e; M=$<TARGET_FILE:mograd>; cd ${cli_dir}
   gan='train inpaint --data inpaint_demo.h5 --frames 48 --hidden 4 --batch 8 --batches-per-epoch 3 --quiet'
   $M --threads 1 $gan --out straight.h5 --epochs 3
   $M --threads 1 $gan --out stopped.h5 --epochs 1
   $M --threads 1 $gan --out stopped.h5 --epochs 3 --resume
   /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/dist/same_training.py straight.last.h5 stopped.last.h5")
set_tests_properties(cli.inpaint_resume_continues_the_straight_run PROPERTIES DEPENDS cli.inpaint_train)

# --cell gru: the generator's BiLSTM becomes a BiGRU of the same size, the checkpoint says so
# (inpaint.cell) and holds its weights under gen.gru, and eval inpaint rebuilds it from the file.
add_test(NAME cli.inpaint_trains_a_gru_generator COMMAND sh -c
  "set -e; M=$<TARGET_FILE:mograd>; cd ${cli_dir}
   $M --threads 1 train inpaint --data inpaint_demo.h5 --cell gru --frames 48 --hidden 4 --batch 8 --epochs 2 --out gru_gan.h5 --quiet
   /usr/bin/python3 -c '
import sys, h5py
names = []
with h5py.File(sys.argv[1]) as f:
    f.visit(names.append)
    cell = f[\"config\"].attrs[\"inpaint.cell\"]
assert (cell.decode() if isinstance(cell, bytes) else str(cell)) == \"gru\", \"inpaint.cell is \" + repr(cell)
assert any(\"gen.gru.0.w_hh\" in n for n in names), \"no GRU weights in the checkpoint\"
assert not any(\"gen.lstm\" in n for n in names), \"an LSTM in a GRU generator\"
' gru_gan.h5
   $M --threads 1 eval inpaint --model gru_gan.h5 --data inpaint_demo.h5 --gap 20 --json | grep -q '\"method\": \"gan_none\"'")
set_tests_properties(cli.inpaint_trains_a_gru_generator PROPERTIES DEPENDS cli.inpaint_train)
