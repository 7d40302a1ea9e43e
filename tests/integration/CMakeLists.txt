include(GoogleTest)
# Integration tests: the real suspd as a separate process, real Cyclone DDS over loopback
# (scripts/dds-loopback.xml), one DDS domain per test so that ctest -j runs them side by side.
add_executable(test_controller test_controller.cpp)
target_link_libraries(test_controller PRIVATE suspftc_dds suspftc_config suspftc_warnings)

# One GoogleTest executable per suite, linked to the DDS layer, told where the real
# binaries are, discovered with the loopback config. Extra arguments are test properties
# (e.g. RUN_SERIAL TRUE) after the default TIMEOUT 120.
function(suspftc_integration_test name)
  add_executable(${name} ${name}.cpp)
  # suspftc_idl: the tests of the wire itself (wire.hpp) write wire messages.
  target_link_libraries(${name} PRIVATE suspftc_dds suspftc_idl GTest::gtest_main Threads::Threads
                                        suspftc_warnings)
  target_compile_definitions(${name} PRIVATE SUSPD_PATH="$<TARGET_FILE:suspd>"
                                             SUSP_PATH="$<TARGET_FILE:susp>"
                                             CONTROLLER_PATH="$<TARGET_FILE:test_controller>"
                                             SUSPFTC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(${name} suspd susp test_controller)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS integration TIMEOUT 120 ${ARGN}
               ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/scripts/dds-loopback.xml")
endfunction()

suspftc_integration_test(test_service)
suspftc_integration_test(test_clients)
suspftc_integration_test(test_actuator_live)
suspftc_integration_test(test_robustness)
# The default watchdog (20 publish periods, 20 ms in realtime) end to end: its test runs the
# daemon and the controller under SCHED_FIFO, which holds beside a CPU hog (0 false trips in 16
# runs; 2 in 13 under the default scheduler). Where this machine refuses SCHED_FIFO (no
# CAP_SYS_NICE) it runs alone instead, so that the rest of the suite cannot starve it.
execute_process(COMMAND chrt -f 1 true RESULT_VARIABLE suspftc_fifo_rc OUTPUT_QUIET ERROR_QUIET)
if(suspftc_fifo_rc EQUAL 0)
  suspftc_integration_test(test_watchdog)
else()
  suspftc_integration_test(test_watchdog RUN_SERIAL TRUE)
endif()
# Run length and susp record's choices (--for, --rate, --max-size, parts); a lost server.
suspftc_integration_test(test_recording)
# One server per vehicle id on a domain (several suspd processes per test).
suspftc_integration_test(test_vehicle_claim)
# Several vehicles in one suspd (--vehicles); domains 186-189 and 194.
suspftc_integration_test(test_fleet)
# DDS Security as an attacker would try it. Its tests share one domain, 230 (Cyclone 0.10.2's
# security documents take no id above 230), so they run one at a time, beside the others.
suspftc_integration_test(test_security RESOURCE_LOCK suspftc_security_domain)
# Per-vehicle authorisation under DDS Security (partitions and the server's check): on the
# same domain, one at a time with test_security.
suspftc_integration_test(test_vehicle_authz RESOURCE_LOCK suspftc_security_domain)
# The 20-recorder load test runs alone: its 21 processes would starve a test beside it.
suspftc_integration_test(test_load TIMEOUT 180 RUN_SERIAL TRUE)
# The vehicle loop's limits (docs/limits.md): pacing woken by commands and signals, refused
# ranges, a wedged vehicle of a fleet, a SIGSTOP of the daemon; domains 163-167.
suspftc_integration_test(test_loop_limits)
# The daemon's state writer thread, against a real (in-process) Cyclone reader.
suspftc_integration_test(test_state_publisher)
target_link_libraries(test_state_publisher PRIVATE suspd_core)

# The paper demo's --fast variant through the real service, both tyres: every figure and table
# is produced, every claim is met with the paper's linear tyre (paper_report.py
# --require-claims fails otherwise), and the report sets each claim on the unilateral tyre
# beside it, with a road-holding table per figure (check_paper_report.py).
add_test(NAME paper_demo_fast
  COMMAND bash -c "rm -rf paper_fast && ${PROJECT_SOURCE_DIR}/scripts/paper_demo.sh --fast --no-build --out paper_fast && for f in fig4 fig5 fig6 fig7 fig8 fig9 fig9-detector; do test -s paper_fast/$f.png || { echo missing $f.png; exit 1; }; done && for t in 'Fig. 4:' 'Fig. 5:' 'Fig. 6:' 'Fig. 7:' 'Fig. 8:' 'Fig. 9:'; do grep -q \"## $t\" paper_fast/report.md || { echo missing table $t; exit 1; }; done && ! grep -q 'not met' paper_fast/report.md && /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_paper_report.py paper_fast"
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(paper_demo_fast PROPERTIES LABELS integration TIMEOUT 300
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/scripts/dds-loopback.xml;BUILD_DIR=${CMAKE_BINARY_DIR};SUSPFTC_DEMO_DOMAIN=200;PAPER_REPORT_ARGS=--require-claims")

# The same demo with DDS Security on (suspd, viewer and operator identities): unchanged claims
# (the paper's linear tyre only: security changes nothing that the second tyre would show).
add_test(NAME paper_demo_fast_secure
  COMMAND bash -c "rm -rf paper_fast_secure && ${PROJECT_SOURCE_DIR}/scripts/paper_demo.sh --fast --secure --tyre linear --no-build --out paper_fast_secure && test -s paper_fast_secure/fig9.png && grep -q '## Fig. 9:' paper_fast_secure/report.md && ! grep -q 'not met' paper_fast_secure/report.md && grep -q 'by operator' paper_fast_secure/csv/heave-fault.commands.log"
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(paper_demo_fast_secure PROPERTIES LABELS integration TIMEOUT 300
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/scripts/dds-loopback.xml;BUILD_DIR=${CMAKE_BINARY_DIR};SUSPFTC_DEMO_DOMAIN=230;PAPER_REPORT_ARGS=--require-claims"
  RESOURCE_LOCK suspftc_security_domain)

# scripts/multi-host-demo.sh: daemons on two simulated hosts (network namespaces on a bridge),
# a client on a third; domain 179, on the namespaces' own links. Skipped (77) without root or
# without the rights to make network namespaces.
add_test(NAME multi_host_demo
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/multi-host-demo.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} 179)
set_tests_properties(multi_host_demo PROPERTIES LABELS integration TIMEOUT 120
  SKIP_RETURN_CODE 77)

# suspd --record to a MAT file and to a CSV, the same run, compared value by value by h5py.
add_test(NAME mat_record_matches_csv
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mat_record.sh $<TARGET_FILE:suspd> 224)
set_tests_properties(mat_record_matches_csv PROPERTIES LABELS integration TIMEOUT 120
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/scripts/dds-loopback.xml")

# Every format from suspd --record and from susp record, loaded by pandas, scipy, h5py and
# Octave, and checked against the simulation (docs/formats.md).
add_test(NAME recording_readers
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/recording_readers.py
    --suspd $<TARGET_FILE:suspd> --susp $<TARGET_FILE:susp>
    --scenario ${PROJECT_SOURCE_DIR}/scenarios/paper/active.yaml --domain 226)
set_tests_properties(recording_readers PROPERTIES LABELS integration TIMEOUT 300
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/scripts/dds-loopback.xml")

# A full disk (a 1 MiB tmpfs) and a SIGKILL under suspd --record, every format: the files
# load, whole rows only, exit 3, no crash. Skipped (77) without a private tmpfs (root).
add_test(NAME recording_failures
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/recording_failures.sh $<TARGET_FILE:suspd>
    ${PROJECT_SOURCE_DIR}/scenarios/paper/active.yaml 227)
set_tests_properties(recording_failures PROPERTIES LABELS integration TIMEOUT 300
  SKIP_RETURN_CODE 77
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/scripts/dds-loopback.xml")

# The command-fuzzing campaign (figures in docs/performance.md); a bounded run is a test.
add_executable(fuzz_commands fuzz_commands.cpp)
target_link_libraries(fuzz_commands PRIVATE suspftc_dds suspftc_idl suspftc_warnings)
target_compile_definitions(fuzz_commands PRIVATE SUSPD_PATH="$<TARGET_FILE:suspd>"
                                                 SUSPFTC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(fuzz_commands suspd)
add_test(NAME fuzz_commands_bounded COMMAND fuzz_commands --commands 5000 --seed 7 --domain 161)
set_tests_properties(fuzz_commands_bounded PROPERTIES LABELS integration TIMEOUT 300
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/scripts/dds-loopback.xml")
# suspd --campaign / --merge: signals, resume, shards under GNU parallel (no DDS involved).
suspftc_integration_test(test_campaign_cli)
# suspsim, the offline program: the same recordings and campaign rows as suspd, bad input,
# no DDS linked (domain 102 for the daemon's side of the comparison).
suspftc_integration_test(test_suspsim)
target_compile_definitions(test_suspsim PRIVATE SUSPSIM_PATH="$<TARGET_FILE:suspsim>")
add_dependencies(test_suspsim suspsim)

# susp web in a real browser (Debian's chromium, headless, over the DevTools protocol): the
# page is served, its plots receive the stream with every sample in the frames' envelopes (a
# one-sample outlier included), its views and controls work, a fault from susp inject and the
# page's own commands show, and bad --port / --bind values are clear errors. The page's defence
# (docs/web.md): an attacker's requests, raw and from pages of another site in the same
# chromium (DNS rebinding included), are all refused and the daemon accepts none; a non-loopback
# --bind needs --allow-remote. Domain 180; the HTTP ports are any free ones (--port 0). It
# prints the frame-rate and CPU figures the README quotes.
add_test(NAME test_web
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_web.py --suspd $<TARGET_FILE:suspd>
          --susp $<TARGET_FILE:susp> --domain 180)
set_tests_properties(test_web PROPERTIES LABELS integration TIMEOUT 240
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/scripts/dds-loopback.xml")
# The same under DDS Security (no browser: the page's side is the same): a viewer's page sees
# the vehicle and its commands are refused, an operator's are acknowledged as the operator's,
# and a page of another site cannot command as the operator.
# On test_security's domain, 230, one at a time with it.
add_test(NAME test_web_secure
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_web.py --suspd $<TARGET_FILE:suspd>
          --susp $<TARGET_FILE:susp> --domain 230 --secure ${PROJECT_SOURCE_DIR}/scripts/make-pki.sh)
set_tests_properties(test_web_secure PROPERTIES LABELS integration TIMEOUT 240
  RESOURCE_LOCK suspftc_security_domain
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/scripts/dds-loopback.xml")
# The README's first screen, run as a newcomer would (its "A live session" commands, read from
# the README): the fault injected is seen on the dash in tmux, and the switch after ftc on.
add_test(NAME test_readme_session
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_readme_session.py
          --readme ${PROJECT_SOURCE_DIR}/README.md --build ${CMAKE_BINARY_DIR} --domain 122)
set_tests_properties(test_readme_session PROPERTIES LABELS integration TIMEOUT 180)

# The sensor-fault campaign as a Slurm job array of 4 shards and a merge job on a one-node
# cluster of Debian's slurm-wlm (scripts/slurm-local.sh, scripts/slurm-campaign.sh): the same
# runs.csv, summary.md and criticality.csv as the local run; a killed task resumes. Skipped (77)
# without sbatch or root. No DDS.
# Release only: under the sanitizers the campaign's 212 runs, made twice (local and as the
# array), pass the test's bound; the campaign code itself is checked under them by the unit
# and CLI campaign tests, and what this adds (sbatch, the array, the merge job) is not code of
# the project's that a sanitizer could check.
if(NOT SUSPFTC_SANITIZE)
  add_test(NAME slurm_campaign
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_campaign.sh $<TARGET_FILE:suspsim> ${PROJECT_SOURCE_DIR})
  set_tests_properties(slurm_campaign PROPERTIES LABELS integration TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()
