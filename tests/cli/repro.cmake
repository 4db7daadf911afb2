# mograd repro end to end on the tests' budget (--budget tiny: the demo corpus, models of a
# few units trained for one epoch, ~20 s): the report exists, is one self-contained file with
# every thesis table's caption, claims, figures and training curves, and the terminal ends
# with the claims summary and the report's path.
add_test(NAME cli.repro_tiny COMMAND sh -c
  "set -e; rm -rf ${cli_dir}/repro; M=$<TARGET_FILE:mograd>
   $M --threads 1 repro --budget tiny --out ${cli_dir}/repro > ${cli_dir}/repro.txt
   R=${cli_dir}/repro/report.html
   for caption in 'Table 4.1' 'Table 4.2' 'Table 5.1' 'Table 6.3' 'Table 6.4' 'Noisy guidance compared with the chapter 4 cleaner' 'Training curves'; do
     grep -q \"<caption>$caption\\|<h2>$caption\" $R || { echo \"missing: $caption\"; exit 1; }
   done
   grep -q '<svg' $R
   grep -q '^[*][*]Table 4.1: ' ${cli_dir}/repro/report.md
   grep -q '^- [*][*]\\(holds\\|does not hold\\)[*][*] ' ${cli_dir}/repro/report.md
   grep -q 'Fig. 5.8: the inner-lip distance' $R
   grep -q '<th>thesis: bezier points</th>' $R
   grep -q '<td>gan_visemes</td><td>[0-9]*</td><td>19</td>' $R
   grep -q 'class=\"holds\"\\|class=\"fails\"' $R
   if grep -q '<script\\|<link\\|src=' $R; then echo 'the report fetches or runs something'; exit 1; fi
   grep -q '^\\[repro 26/26\\]' ${cli_dir}/repro.txt
   grep -q '<td>gan_none</td><td>[0-9]*</td><td>62</td>' $R
   grep -q '<caption>Noisy guidance as §6.3.3.2: whole performance test takes' $R
   grep -q 'noisy guidance: noisy-guided GAN on whole erased takes' ${cli_dir}/repro/report.md
   grep -q '<caption>Table 5.1 leave-one-subject-out, the thesis' $R
   grep -q 'leave-one-subject-out, the thesis.s β = 1: ' ${cli_dir}/repro/report.md
   grep -q '<caption>Gap filling (visemes guidance), the thesis' $R
   grep -q 'visemes guidance, the thesis.s loss weights: ' ${cli_dir}/repro/report.md
   grep -q '<caption>Table 5.1, the thesis' $R
   grep -q 'the thesis.s β = 1: ' ${cli_dir}/repro/report.md
   grep -q 'claims hold' ${cli_dir}/repro.txt
   grep -q \"^Report: ${cli_dir}/repro/report.html\" ${cli_dir}/repro.txt")
set_tests_properties(cli.repro_tiny PROPERTIES TIMEOUT 900 FIXTURES_SETUP repro_report)  # the sanitizer build: six LOSO trainings among the steps
# The same report as a browser shows it: Debian's chromium renders it headless (no server, no
# network) and the rendered DOM holds the thesis's tables and the inline figures.
find_program(CHROMIUM chromium)
if(CHROMIUM)
  add_test(NAME cli.repro_report_renders COMMAND sh -c
    "set -e; timeout 90 ${CHROMIUM} --headless --no-sandbox --disable-gpu --dump-dom file://${cli_dir}/repro/report.html 2> /dev/null > ${cli_dir}/repro_dom.html
     /usr/bin/python3 -c '
import re, sys
dom = open(sys.argv[1]).read()
captions = re.findall(r\"<caption>(.*?)</caption>\", dom)
for table in (\"Table 4.1\", \"Table 4.2\", \"Table 5.1\", \"Table 6.3\", \"Table 6.4\", \"Noisy guidance\"):
    assert any(c.startswith(table) for c in captions), (table, captions)
assert dom.count(\"<svg\") >= 5, dom.count(\"<svg\")
assert dom.count(\"<polyline\") >= 5
' ${cli_dir}/repro_dom.html")
  set_tests_properties(cli.repro_report_renders PROPERTIES TIMEOUT 120 FIXTURES_REQUIRED repro_report)
endif()
# A bad budget is one clear error.
add_test(NAME cli.repro_unknown_budget COMMAND sh -c
  "if $<TARGET_FILE:mograd> repro --budget huge --out ${cli_dir}/repro_bad 2> ${cli_dir}/repro_bad.txt; then exit 1; fi
   grep -q \"unknown budget 'huge': expected quick, full or tiny\" ${cli_dir}/repro_bad.txt")
# --resume on a second tiny run, as if it had been stopped during the visemes GAN's training
# (its record has no seconds yet) and before the first GAN evaluation: the finished steps are
# read back, the training continues from its last checkpoint, the evaluation runs again, and
# the report is written whole.
add_test(NAME cli.repro_resume COMMAND sh -c
  "set -e; D=${cli_dir}/repro_resume; M=$<TARGET_FILE:mograd>; rm -rf $D
   $M --threads 1 repro --budget tiny --out $D > /dev/null
   sed -i '/^seconds/d' $D/logs/11_inpaint.step; rm $D/logs/19_inpaint.step $D/report.html
   $M --threads 1 repro --budget tiny --out $D --resume > $D.txt
   test $(grep -c 'finished by an earlier run; not run again$' $D.txt) = 24
   grep -q '^\\[repro 11/26\\] train the ch. 6 GAN, visemes guidance .*continued from its last checkpoint; the time is this run.s part$' $D.txt
   grep -q '^\\[repro 19/26\\] evaluate the visemes GAN .*19_inpaint.txt)$' $D.txt
   grep -q '^seconds: ' $D/logs/11_inpaint.step
   grep -q 'resuming .*gan_visemes.last.h5 after epoch 1' $D/logs/11_inpaint.txt
   grep -q '<caption>Table 6.3' $D/report.html
   grep -q 'Resumed (--resume): 25 of the 26 steps ran, in part or whole, before this run' $D/report.md
   grep -q '^| train the ch. 4 cleaner (finished by an earlier run; not run again) | ' $D/report.md
   grep -q 'claims hold' $D.txt")
set_tests_properties(cli.repro_resume PROPERTIES TIMEOUT 1200)  # two tiny runs, under the sanitizer too
# scripts/readme-results quotes a run's report.md between a page's markers: the tables come
# through, the run's absolute directory is written as --as, and the text outside is kept.
add_test(NAME cli.readme_results_quotes_the_report COMMAND sh -c
  "set -e; R=${cli_dir}/readme_results.md
   printf 'before\\n<!-- repro-results:begin -->\\nold\\n<!-- repro-results:end -->\\nafter\\n' > $R
   /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/readme-results ${cli_dir}/repro --into $R --as full/ > /dev/null
   head -1 $R | grep -qx before; tail -1 $R | grep -qx after
   if grep -qx old $R; then echo 'the old block stayed'; exit 1; fi
   grep -q '^[*][*]Table 5.1, the thesis.s β = 1' $R
   grep -q '^### Chapter 4: the real-time cleaner' $R
   grep -q 'train cleaner --group performance --out full/models/cleaner.h5' $R
   if grep -q '${cli_dir}' $R; then echo 'an absolute path stayed'; exit 1; fi")
set_tests_properties(cli.readme_results_quotes_the_report PROPERTIES TIMEOUT 30 FIXTURES_REQUIRED repro_report)
# mograd edit does what it says, on the tiny run's editing model (tests/cli/edit_holds_controls.py):
# every control and alias, moved down and up by a fifth of its range, measures back within 10 %
# of its targets and the take outside the edit is the input's; without the fit to the controls
# (--no-control-fit, the system's output alone) some edits miss, so the test can fail.
add_test(NAME cli.edit_holds_its_controls COMMAND sh -c
  "set -e; P=${PROJECT_SOURCE_DIR}/tests/cli/edit_holds_controls.py; M=$<TARGET_FILE:mograd>; R=${cli_dir}/repro
   /usr/bin/python3 $P $M $R/models/editing.h5 $R/demo.h5 ${cli_dir}/edit_holds
   /usr/bin/python3 $P $M $R/models/editing.h5 $R/demo.h5 ${cli_dir}/edit_holds_no_fit --no-control-fit")
# About 90 runs of mograd: seconds natively, minutes under the sanitizers.
set_tests_properties(cli.edit_holds_its_controls PROPERTIES TIMEOUT 900 FIXTURES_REQUIRED repro_report)
