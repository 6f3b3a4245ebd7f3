find_package(GTest REQUIRED)
include(GoogleTest)

function(rehabopt_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE rehabopt::engine GTest::gtest_main rehabopt_warnings)
  target_compile_definitions(${name} PRIVATE
    REHABOPT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    REHABOPT_CLI="$<TARGET_FILE:rehabopt>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

rehabopt_test(test_gh_joint test_gh_joint.cpp)
rehabopt_test(test_gh_evaluators test_gh_evaluators.cpp)
rehabopt_test(test_arm test_arm.cpp)
rehabopt_test(test_arm_follower test_arm_follower.cpp)
rehabopt_test(test_body_clearance test_body_clearance.cpp)
rehabopt_test(test_arm_targets test_arm_targets.cpp)
rehabopt_test(test_compatibility test_compatibility.cpp)
target_link_libraries(test_compatibility PRIVATE TBB::tbb)
rehabopt_test(test_connected_postures test_connected_postures.cpp)
target_link_libraries(test_connected_postures PRIVATE TBB::tbb)
# Ipopt as the independent solver of the tension LP and QP (the oracle of two tests).
add_library(rehabopt_ipopt_oracle STATIC ipopt_small_qp.cpp)
target_link_libraries(rehabopt_ipopt_oracle PUBLIC PkgConfig::Ipopt Eigen3::Eigen PRIVATE rehabopt_warnings)
rehabopt_test(test_cable_robot test_cable_robot.cpp)
target_link_libraries(test_cable_robot PRIVATE rehabopt_ipopt_oracle TBB::tbb)
rehabopt_test(test_cable_studies test_cable_studies.cpp)
rehabopt_test(test_cable_layouts test_cable_layouts.cpp)
rehabopt_test(test_interference test_interference.cpp)
rehabopt_test(test_spatial_interference test_spatial_interference.cpp)
rehabopt_test(test_cable_trajectory test_cable_trajectory.cpp)
target_link_libraries(test_spatial_interference PRIVATE rehabopt_ipopt_oracle TBB::tbb)
target_link_libraries(test_interference PRIVATE TBB::tbb)
rehabopt_test(test_spatial_cable_robot test_spatial_cable_robot.cpp)
target_link_libraries(test_spatial_cable_robot PRIVATE TBB::tbb)
rehabopt_test(test_spatial_analyses test_spatial_analyses.cpp)
target_link_libraries(test_spatial_analyses PRIVATE rehabopt_ipopt_oracle TBB::tbb)
rehabopt_test(test_thread_safety test_thread_safety.cpp)
target_link_libraries(test_thread_safety PRIVATE TBB::tbb)
target_link_libraries(test_cable_layouts PRIVATE rehabopt_ipopt_oracle)
rehabopt_test(test_solvers test_solvers.cpp)
rehabopt_test(test_pagmo test_pagmo.cpp)
target_link_libraries(test_pagmo PRIVATE Pagmo::pagmo TBB::tbb)
rehabopt_test(test_study test_study.cpp)
rehabopt_test(test_requirements test_requirements.cpp)
rehabopt_test(test_derived_parameters test_derived_parameters.cpp)
target_link_libraries(test_derived_parameters PRIVATE TBB::tbb)
rehabopt_test(test_cli test_cli.cpp)
rehabopt_test(test_record test_record.cpp)
add_dependencies(test_record rehabopt)
rehabopt_test(test_batch test_batch.cpp)
add_dependencies(test_batch rehabopt)
# Batches under mpirun (3 ranks on 2 cores: oversubscribed).
rehabopt_test(test_mpi_batch test_mpi_batch.cpp)
target_compile_definitions(test_mpi_batch PRIVATE REHABOPT_MPIEXEC="${MPIEXEC_EXECUTABLE}")
add_dependencies(test_mpi_batch rehabopt)
rehabopt_test(test_reliability test_reliability.cpp)
add_dependencies(test_reliability rehabopt)
rehabopt_test(test_results_folders test_results_folders.cpp)
add_dependencies(test_results_folders rehabopt)
rehabopt_test(test_stops test_stops.cpp)
add_dependencies(test_stops rehabopt)
rehabopt_test(test_doc_claims test_doc_claims.cpp)
rehabopt_test(test_run_summary test_run_summary.cpp)
add_dependencies(test_doc_claims rehabopt)
rehabopt_test(test_report test_report.cpp)
add_dependencies(test_report rehabopt)
rehabopt_test(test_cli_pages test_cli_pages.cpp)
target_compile_definitions(test_cli_pages PRIVATE REHABOPT_CLI_PAGES="${PROJECT_BINARY_DIR}/cli")
add_dependencies(test_cli_pages rehabopt rehabopt_cli_pages)
add_dependencies(test_cli rehabopt)
add_dependencies(test_cable_studies rehabopt)

# The CLI of a build without Ipopt and Ceres (builds a second copy: about a minute).
add_test(NAME MinimalBuild.ReportsUnavailableBackEnds
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/minimal_build.sh ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/minimal)
set_tests_properties(MinimalBuild.ReportsUnavailableBackEnds PROPERTIES TIMEOUT 1200 LABELS second-build)

# The installed package used from another CMake project (builds a small program: half a
# minute). Not in the sanitizer pass: the program is built without the sanitizers.
add_test(NAME Install.AnOutOfTreeProgramUsesTheInstalledPackage
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_and_consume.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/install)
set_tests_properties(Install.AnOutOfTreeProgramUsesTheInstalledPackage PROPERTIES TIMEOUT 900 LABELS second-build)

# Every shipped study's report, rendered by headless Chromium (scripts/check_report.sh), and
# its summary read back as written (summary_round_trip).
add_executable(summary_round_trip summary_round_trip.cpp)
target_link_libraries(summary_round_trip PRIVATE rehabopt::engine rehabopt_warnings)
add_test(NAME Reports.RenderInHeadlessChromium
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reports_in_browser.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:rehabopt>
                 ${CMAKE_CURRENT_BINARY_DIR}/reports $<TARGET_FILE:summary_round_trip>)
# Every shipped study, run and rendered: about 11 minutes under ASan on 2 cores.
set_tests_properties(Reports.RenderInHeadlessChromium PROPERTIES TIMEOUT 1800)
