# Scale (issue 10, item 7; docs/reliability.md, "Scale"), measured from the outside by the kernel's peak
# RSS of each mograd run (wait4's ru_maxrss: what /usr/bin/time -v reports).

# The streamed cleaner runs in constant memory: 1 and 10 minutes at 120 fps (7 200 and
# 72 000 frames) through `mograd clean --stream` with a thesis-sized network (2 x 128), fed
# from a pipe; the peaks may differ by at most 2 MiB (tests/cli/stream_memory.py says why).
# ~5 s on an idle 2-core machine; docs/reliability.md's hour (432 000 frames) is the same script with
# --long-minutes 60.
add_test(NAME cli.clean_stream_constant_memory COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/stream_memory.py
         $<TARGET_FILE:mograd> ${cli_dir}/stream_memory --short-minutes 1 --long-minutes 10)
set_tests_properties(cli.clean_stream_constant_memory PROPERTIES TIMEOUT 120)

# Training on the thesis preset (406 458 frames) stays under 4 GiB. What CI can afford: the
# corpus synthesised (4 s), then the training whose peak is the largest, the cleaner's, on
# all of it (the whole corpus loaded and cut into windows, as every training does first)
# for 2 batches and the whole validation: 0.42 GiB, 9-26 s on the shared 2 cores. Its full
# first epoch peaked at 0.55 GiB, the GAN's at 0.46, the regressor's and Holden's at 0.31 and
# 0.29 (bench/RESULTS.md, 2026-12-12 17:05–17:14 UTC; docs/reliability.md, "Scale"), so the others are left out: the regressor has no
# --batches-per-epoch and an epoch of its 6 stages takes 5 minutes; the GAN would add ~8 s
# to check a smaller peak.
set(peak_rss ${CMAKE_CURRENT_SOURCE_DIR}/peak_rss.py)
set(scale_dir ${cli_dir}/scale)
add_test(NAME cli.thesis_training_under_4GiB COMMAND sh -c
  "set -e; rm -rf ${scale_dir} && mkdir -p ${scale_dir} && cd ${scale_dir}
   $<TARGET_FILE:mograd> synth --preset thesis --out thesis.h5 > /dev/null
   /usr/bin/python3 ${peak_rss} 4096 $<TARGET_FILE:mograd> --threads 2 train cleaner --data thesis.h5 --out c.h5 --epochs 1 --batches-per-epoch 2 --quiet
   cd .. && rm -rf ${scale_dir}")
set_tests_properties(cli.thesis_training_under_4GiB PROPERTIES TIMEOUT 300)

# A training's memory follows the window, not the sequence: one 10^6-frame take (272 MB of
# tracks) trained for a batch peaked at 2.6 GB when the cleaner's input statistics took every
# frame at once (issue 22); in chunks, 0.40 GiB. The limit leaves room for the data twice.
set(long_take_dir ${cli_dir}/long_take)
add_test(NAME cli.long_take_training_follows_the_window COMMAND sh -c
  "set -e; rm -rf ${long_take_dir} && mkdir -p ${long_take_dir} && cd ${long_take_dir}
   $<TARGET_FILE:mograd> synth --preset demo --out demo.h5 > /dev/null
   /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/long_take.py demo.h5 long.h5 1000000
   /usr/bin/python3 ${peak_rss} 800 $<TARGET_FILE:mograd> --threads 2 train cleaner --data long.h5 --out c.h5 --epochs 1 --batches-per-epoch 1 --quiet
   cd .. && rm -rf ${long_take_dir}")
set_tests_properties(cli.long_take_training_follows_the_window PROPERTIES TIMEOUT 300)
