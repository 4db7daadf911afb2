# Training logs (included by CMakeLists.txt): every training writes its per-epoch CSV beside
# its checkpoint (the cleaner, chapter 5's stages in <model>.runs/, the GAN), `mograd plot
# --log` draws one (a panel per metric, a legend entry each), and a missing or malformed log
# is one clear error naming the file and the line. Tiny models, one or three epochs: seconds.
set(plot_log_dir ${CMAKE_CURRENT_BINARY_DIR}/plot_log_work)
file(MAKE_DIRECTORY ${plot_log_dir})
add_test(NAME cli.plot_training_log COMMAND sh -c
  "set -e; cd ${plot_log_dir}; M=$<TARGET_FILE:mograd>; rm -rf c.* e.* e.runs g.* *.svg
   $M synth --preset demo --out demo.h5 > /dev/null
   $M --threads 1 train cleaner --data demo.h5 --out c.h5 --epochs 3 --hidden 16 --layers 1 --quiet
   $M --threads 1 plot --log c.log.csv | grep -q '^c.log.svg: 5 metrics over 3 epochs$'
   test $(grep -c '<polyline' c.log.svg) -eq 5
   for metric in loss mse der dis val_loss; do grep -q \">$metric</text>\" c.log.svg || { echo \"no $metric\"; exit 1; }; done
   grep -q '>epoch</text>' c.log.svg
   $M plot --log c.log.csv --out curves.svg > /dev/null && grep -q '<svg' curves.svg
   $M --threads 1 train regressor --data demo.h5 --out e.h5 --epochs 1 --widths 8,16 --quiet > /dev/null
   test $(ls e.runs/*.log.csv | wc -l) -eq 6
   $M plot --log e.runs/lower_face.regressor.log.csv --out e.svg | grep -q '^e.svg: 3 metrics over 1 epochs$'
   $M --threads 1 train inpaint --data demo.h5 --out g.h5 --frames 48 --hidden 8 --batch 8 --epochs 1 --quiet > /dev/null
   $M plot --log g.log.csv | grep -q '^g.log.svg: 14 metrics over 1 epochs$'")
set_tests_properties(cli.plot_training_log PROPERTIES TIMEOUT 120)

add_test(NAME cli.plot_rejects_bad_logs COMMAND sh -c
  "cd ${plot_log_dir}; M=$<TARGET_FILE:mograd>
   fails() { if $M plot --log $1 --out bad.svg 2> err.txt; then echo \"$1 accepted\"; exit 1; fi
             grep -q \"$2\" err.txt || { cat err.txt; exit 1; }; test ! -e bad.svg; }
   fails none.log.csv 'none.log.csv: cannot read the training log'
   printf '' > empty.log.csv; fails empty.log.csv 'empty.log.csv:1: empty, expected a header'
   printf 'time,loss\\n1,2\\n' > header.log.csv; fails header.log.csv \"header.log.csv:1: expected a header 'epoch,seconds,...'\"
   printf 'epoch,seconds,loss\\n1,0.5,0.1\\n2,1.0\\n' > short.log.csv; fails short.log.csv 'short.log.csv:3: 2 cells, expected 3'
   printf 'epoch,seconds,loss\\n1,0.5,0.1x\\n' > cell.log.csv; fails cell.log.csv \"cell.log.csv:2: column 3 (loss): '0.1x' is not a number\"
   printf 'epoch,seconds,loss\\n1,,0.1\\n' > seconds.log.csv
   fails seconds.log.csv \"seconds.log.csv:2: column 2 (seconds): '' is not a number\"
   printf 'epoch,seconds,loss\\n1,0.5,\\n2,1.0,0.1\\n' > gap.log.csv; $M plot --log gap.log.csv --out gap.svg > /dev/null || exit 1
   printf 'epoch,seconds,loss\\n' > rows.log.csv; fails rows.log.csv 'rows.log.csv: a header but no epoch rows'
   $M plot demo.h5 --seq x 2> err.txt && exit 1; test $? -eq 2 && grep -q -- '^mograd: error: plot: --channels and --out are required' err.txt
   $M plot 2> err.txt && exit 1; test $? -eq 2 && test $(wc -l < err.txt) -eq 1 && grep -q '^mograd: error: plot: give a take' err.txt")
set_tests_properties(cli.plot_rejects_bad_logs PROPERTIES DEPENDS cli.plot_training_log)
