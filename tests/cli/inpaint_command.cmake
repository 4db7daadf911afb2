# mograd inpaint through the program: a tiny model trained for an epoch on the demo corpus
# fills a gap of a Live Link Face export twice; both outputs keep the layout and the rows
# before the gap byte for byte, the weights in [0, 1] unless --raw, the plot is written, and a
# bad mask fails with a clear line.
add_test(NAME cli.inpaint_command COMMAND sh -c
  "set -e; cd ${cli_dir}; M=$<TARGET_FILE:mograd>
   rm -f inpaint_cmd_take_1.csv inpaint_cmd_take_2.csv inpaint_cmd.svg
   $M synth --preset demo --out inpaint_cmd_demo.h5 > /dev/null
   $M --threads 1 train inpaint --data inpaint_cmd_demo.h5 --out inpaint_cmd.h5 --frames 48 --hidden 16 --batch 8 --epochs 1 > /dev/null
   $M export --in inpaint_cmd_demo.h5 --seq speech_s04_001 --out inpaint_cmd_in.csv --layout llf > /dev/null
   $M --threads 1 inpaint --model inpaint_cmd.h5 --in inpaint_cmd_in.csv --mask 20:60 --samples 2 --out inpaint_cmd_take.csv --plot inpaint_cmd.svg > inpaint_cmd.txt 2>&1
   grep -q 'inpaint_cmd_take_2.csv: 40 of [0-9]* frames filled' inpaint_cmd.txt
   head -n 1 inpaint_cmd_take_1.csv | grep -q '^Timecode,BlendshapeCount,'
   sed -n 1,21p inpaint_cmd_in.csv > before.txt; sed -n 1,21p inpaint_cmd_take_1.csv | cmp -s - before.txt
   test \"$(wc -l < inpaint_cmd_take_2.csv)\" = \"$(wc -l < inpaint_cmd_in.csv)\"
   ! cmp -s inpaint_cmd_take_1.csv inpaint_cmd_take_2.csv
   grep -q '<polyline' inpaint_cmd.svg && grep -q 'linear' inpaint_cmd.svg && grep -q 'jawOpen' inpaint_cmd.svg
   $M --threads 1 inpaint --model inpaint_cmd.h5 --in inpaint_cmd_in.csv --mask 20:60 --raw --out inpaint_cmd_raw.csv > /dev/null
   /usr/bin/python3 -c '
import sys
cells = lambda p: [float(x) for r in [l.strip().split(\",\") for l in open(p)][1:] for x in r[2:54]]
clipped, raw = cells(sys.argv[1]), cells(sys.argv[2])
assert all(0 <= v <= 1 for v in clipped), \"a filled weight outside [0, 1] by default\"
assert any(not 0 <= v <= 1 for v in raw), \"--raw gave nothing outside [0, 1]: the check shows nothing\"
' inpaint_cmd_take_1.csv inpaint_cmd_raw.csv
   if $M inpaint --model inpaint_cmd.h5 --in inpaint_cmd_in.csv --mask 60:20 --out bad.csv 2> inpaint_cmd_err.txt; then exit 1; fi
   grep -q \"error: inpaint: --mask '60:20': range 1 (60:20) is empty, expected a < b\" inpaint_cmd_err.txt && test ! -e bad.csv")
set_tests_properties(cli.inpaint_command PROPERTIES TIMEOUT 300)
