# `mograd bench` (included by CMakeLists.txt): every workload runs at a tiny size and prints
# its JSON row; an unknown workload is a usage error.
add_test(NAME cli.bench_json_rows COMMAND sh -c
  "set -e; M=$<TARGET_FILE:mograd>
   for w in cleaner regressor autoencoder lstm conv1d; do
     $M --threads 1 bench $w --batch 2 --frames 16 --repeats 2 --warmup 1 --json |
       grep -q \"^{\\\"name\\\": \\\"$w\\\", \\\"threads\\\": 1, \\\"batch\\\": 2, \\\"frames\\\": 16, \\\"median_s\\\": [0-9.e-]*, \\\"frames_per_s\\\": [0-9.e+]*}$\"
   done
   $M --threads 1 bench stream --repeats 2 --json | grep -q '\"name\": \"stream\", \"threads\": 1, \"batch\": 1, \"frames\": 1'
   $M bench cleaner --batch 2 --frames 8 --repeats 1 | grep -q '^cleaner: batch 2, 8 frames, '")
add_test(NAME cli.bench_unknown_workload COMMAND mograd bench nope)
set_tests_properties(cli.bench_unknown_workload PROPERTIES WILL_FAIL TRUE)
