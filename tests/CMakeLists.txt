# One gtest binary, registered case by case with ctest; tests/ mirrors src/.
find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB GALAXY_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*_tests.cpp)
if(NOT GALAXYVDB_WITH_GPU)
  list(FILTER GALAXY_TEST_SOURCES EXCLUDE REGEX "/gpu/")
  message(STATUS "GALAXYVDB_WITH_GPU=OFF: skipping the GPU tests (tests/gpu: Gpu.*, ViewController.*; Cli.View*; "
                 "the view and flyby --gpu checks of Cli.Safety.*); Cli.NoGpu checks the tool's error instead")
endif()
add_executable(galaxy_tests ${GALAXY_TEST_SOURCES} test_util.cpp)
target_include_directories(galaxy_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(galaxy_tests PRIVATE galaxy GTest::gtest_main OpenImageIO::OpenImageIO)
target_compile_definitions(galaxy_tests PRIVATE
  GALAXYVDB_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
  GALAXYVDB_SHADER_DIR="${PROJECT_SOURCE_DIR}/shaders"
  GALAXYVDB_OCIO_CONFIG_FILE="${PROJECT_SOURCE_DIR}/pipeline/ocio/config.ocio"
  GALAXYVDB_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data")
# Each case is its own ctest (its own process), except the suites whose cases share a heavy static fixture (a
# reconstruction, M81's pre-processing, a volume): those run as one ctest per suite, so the fixture is built once
# per run instead of once per case (`ctest -R M81 -V` still lists every case).
set(GALAXY_SHARED_FIXTURE_SUITES M81 Recon Recon3d StarColorMap)
list(TRANSFORM GALAXY_SHARED_FIXTURE_SUITES APPEND ".*" OUTPUT_VARIABLE _suite_filters)
string(REPLACE ";" ":" _suite_filters "${_suite_filters}")
gtest_discover_tests(galaxy_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-${_suite_filters}" PROPERTIES TIMEOUT 300 LABELS unit)
foreach(suite ${GALAXY_SHARED_FIXTURE_SUITES})
  add_test(NAME ${suite} COMMAND galaxy_tests --gtest_filter=${suite}.*)
  set_tests_properties(${suite} PROPERTIES TIMEOUT 600) # labelled unit below
endforeach()

# The shared model header must also be valid GLSL 4.50.
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
add_test(NAME Shaders.ModelHeaderValidatesAsGlsl
  COMMAND ${CMAKE_COMMAND} -DVALIDATOR=${GLSLANG_VALIDATOR} -DSHADER_DIR=${PROJECT_SOURCE_DIR}/shaders
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/model_check.frag -P ${CMAKE_CURRENT_SOURCE_DIR}/shaders/validate_glsl.cmake)

# The assembled GLSL ray-marcher (PNanoVDB + model header + march.glsl) and the vertex shader.
add_test(NAME Shaders.MarchShaderValidates COMMAND ${GLSLANG_VALIDATOR} ${PROJECT_BINARY_DIR}/shaders/march_assembled.frag)
add_test(NAME Shaders.FullscreenVertexShaderValidates COMMAND ${GLSLANG_VALIDATOR} ${PROJECT_SOURCE_DIR}/shaders/fullscreen.vert)

# Set up once: the resolution-32 synthetic galaxy most CLI scripts start from (cli_lib.sh's synth32 copies it; a
# script run by hand makes its own).
set(GALAXY_TEST_G32 ${CMAKE_CURRENT_BINARY_DIR}/fixtures/g32.vdb)
add_test(NAME Fixture.Synth32
  COMMAND bash -c "mkdir -p \"$1\" && \"$0\" synth -o \"$1/g32.vdb\" --resolution 32 --table-photons 2000 -q >/dev/null"
          $<TARGET_FILE:galaxyvdb> ${CMAKE_CURRENT_BINARY_DIR}/fixtures)
set_tests_properties(Fixture.Synth32 PROPERTIES FIXTURES_SETUP synth32)

# The CLI: errors name the file and exit non-zero, no partial output.
add_test(NAME Cli.ErrorsAndOutputs
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/cli_tests.sh $<TARGET_FILE:galaxyvdb> ${CMAKE_CURRENT_BINARY_DIR}/cli_tmp)

add_test(NAME Cli.ReconEndToEnd
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/recon_cli_tests.sh $<TARGET_FILE:galaxyvdb> ${CMAKE_CURRENT_BINARY_DIR}/recon_cli_tmp
          ${PROJECT_SOURCE_DIR}/tests/data)

# Fly-bys and grading end to end: sequences, resuming, frame ranges, the domemaster overlay, OCIO.
add_test(NAME Cli.FlybyAndGrade
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/flyby_cli_tests.sh $<TARGET_FILE:galaxyvdb> ${CMAKE_CURRENT_BINARY_DIR}/flyby_cli_tmp)
set_tests_properties(Cli.FlybyAndGrade PROPERTIES TIMEOUT 600)

# Nothing lost, nothing partial: foreign folders survive folder outputs unless --force,
# bad options and oversized jobs are refused before any output, -o is .exr, grade takes EXRs only.
foreach(part FolderOutputs NothingPartial MemoryBeforeAllocation RenderOutputIsExr GradeRefusesNonExr InclinationLimit
             FrameProvenance FpsAgree DomeSubject ReconEta Report)
  add_test(NAME Cli.Safety.${part}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/safety_cli_tests.sh $<TARGET_FILE:galaxyvdb>
            ${CMAKE_CURRENT_BINARY_DIR}/safety_cli_tmp/${part} ${part})
  # Without GPU support the view and flyby --gpu checks are skipped (each says so).
  set_tests_properties(Cli.Safety.${part} PROPERTIES ENVIRONMENT GALAXYVDB_WITH_GPU=$<IF:$<BOOL:${GALAXYVDB_WITH_GPU}>,ON,OFF>)
endforeach()
set_tests_properties(Cli.Safety.FolderOutputs PROPERTIES TIMEOUT 600)
# Hostile input and faults (issue 19): values that would inject a line into a Slurm job script are refused and a
# DIR with metacharacters works there; user-supplied names are escaped in report.html and index.html; on a full disk
# (a small tmpfs; skipped, 77, unless root) state files keep their previous contents and the error says why; recon
# never replaces a folder holding one of its inputs; small files that declare huge VDBs or FITS images, and recon's
# --thickness-ratio and --depth out of range, are refused before allocating; so are scales that make voxels no renderer
# marches.
foreach(part SlurmScripts SlurmAllOrNothing NamesAndNumbers ReportHtml FullDisk ForceKeepsInputs HugeVdb HugeFits ThicknessRatio VoxelSize)
  add_test(NAME Cli.Hostile.${part}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/hostile_cli_tests.sh $<TARGET_FILE:galaxyvdb>
            ${CMAKE_CURRENT_BINARY_DIR}/hostile_cli_tmp/${part} ${part})
  set_tests_properties(Cli.Hostile.${part} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endforeach()
# report.html and batch's index.html in headless Chromium: images load, links resolve, no console error or script
# dialog, alt text, no sideways scrolling at a laptop's width; screenshots in browser_tmp/shots (skipped without
# Chromium).
add_test(NAME Cli.Browser COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/browser_tests.sh $<TARGET_FILE:galaxyvdb>
                                  ${CMAKE_CURRENT_BINARY_DIR}/browser_tmp)
set_tests_properties(Cli.Browser PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77)
# `cmake --install` into a scratch prefix, moved, finds its data; every README command runs; the report reads.
add_test(NAME Cli.Install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/install_tests.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/install_tmp)
add_test(NAME Cli.ReadmeCommands
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/readme_commands_tests.sh $<TARGET_FILE:galaxyvdb> ${CMAKE_CURRENT_BINARY_DIR}/readme_tmp)
set_tests_properties(Cli.ReadmeCommands PROPERTIES TIMEOUT 600)

if(GALAXYVDB_WITH_GPU)
  # The GLSL viewer's CLI on llvmpipe: errors (no display, OpenGL < 4.3, GPU memory limit, bad VDBs),
  # headless frames against the CPU render; and a real window under Xvfb (skipped without xvfb-run).
  add_test(NAME Cli.ViewErrorsAndHeadless
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/view_cli_tests.sh $<TARGET_FILE:galaxyvdb> ${CMAKE_CURRENT_BINARY_DIR}/view_cli_tmp headless)
  add_test(NAME Cli.ViewWindowUnderXvfb
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/view_cli_tests.sh $<TARGET_FILE:galaxyvdb> ${CMAKE_CURRENT_BINARY_DIR}/view_window_tmp window)
  set_tests_properties(Cli.ViewErrorsAndHeadless Cli.ViewWindowUnderXvfb PROPERTIES TIMEOUT 300)
  set_tests_properties(Cli.ViewWindowUnderXvfb PROPERTIES SKIP_RETURN_CODE 77)
else()
  # Built without GPU support: `view` and `flyby --gpu` say so, exit 1 and write nothing.
  add_test(NAME Cli.NoGpu
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/nogpu_cli_tests.sh $<TARGET_FILE:galaxyvdb> ${CMAKE_CURRENT_BINARY_DIR}/nogpu_tmp)
endif()

# Short stages (README, Layout): no function in src/ or shaders/ longer than 80 lines without a "// long:" reason.
find_program(PYTHON3 python3 REQUIRED)
add_test(NAME Lint.FunctionLength
         COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/lint/function_length.py 80 ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/shaders)

# The library's layers: core/, image/ and preprocess/ include nothing above them, and the pre-processing chain links
# with galaxy_preprocess and galaxy_base alone (galaxy_preprocess_check), giving the geometry galaxyvdb geometry gives.
add_test(NAME Lint.ModuleLayers COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/lint/module_layers.py ${PROJECT_SOURCE_DIR}/src)
add_test(NAME Lint.PreprocessLinksAlone
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/preprocess_alone.sh $<TARGET_FILE:galaxy_preprocess_check> $<TARGET_FILE:galaxyvdb>
          ${PROJECT_SOURCE_DIR}/tests/data/real/m61.png)

# The shipped colour config passes ociocheck.
find_program(OCIOCHECK ociocheck REQUIRED)
add_test(NAME Color.ConfigPassesOciocheck COMMAND ${OCIOCHECK} --iconfig ${PROJECT_SOURCE_DIR}/pipeline/ocio/config.ocio)
set_tests_properties(Color.ConfigPassesOciocheck PROPERTIES PASS_REGULAR_EXPRESSION "Validation[^\n]*\n[ ]*passed" FAIL_REGULAR_EXPRESSION "ERROR")

if(GALAXYVDB_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Blender/Cycles: the add-on in headless Blender and plain Python, Cycles' match material
# against the CPU reference, the physical material, the domemaster fisheye, bad input, two runs into one
# folder. Skipped (77) only without Blender; pipeline/common.sh installs blender and python3-openvdb.
foreach(part addon parity physical fisheye errors resume concurrent)
  add_test(NAME Blender.${part}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/blender_cli_tests.sh $<TARGET_FILE:galaxyvdb>
            ${CMAKE_CURRENT_BINARY_DIR}/blender_tmp/${part} ${PROJECT_SOURCE_DIR} ${part})
  set_tests_properties(Blender.${part} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endforeach()
# Batch: a catalogue of three small synthetic galaxies on this machine (outputs, resume after SIGKILL,
# a changed option, a bad input), and on a private single-node Slurm cluster the test starts and stops itself
# (skipped, exit 77, only when Slurm is not installed).
foreach(part run kill change bad damaged)
  add_test(NAME Cli.Batch.Local.${part}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/batch_cli_tests.sh $<TARGET_FILE:galaxyvdb>
            ${CMAKE_CURRENT_BINARY_DIR}/batch_cli_tmp/${part} ${part})
  set_tests_properties(Cli.Batch.Local.${part} PROPERTIES TIMEOUT 900)
endforeach()
add_test(NAME Cli.Batch.Slurm
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/batch_slurm_tests.sh $<TARGET_FILE:galaxyvdb> ${CMAKE_CURRENT_BINARY_DIR}/batch_slurm_tmp)
set_tests_properties(Cli.Batch.Slurm PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)

# The geometry on 18 real photographs against the literature (tests/data/real/galaxies.json).
add_test(NAME Geometry.RealPhotographs
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/tools/real_geometry_tests.py $<TARGET_FILE:galaxyvdb>
          ${PROJECT_SOURCE_DIR}/tests/data/real ${CMAKE_CURRENT_BINARY_DIR}/real_geometry_tmp)

# Labels (keep this block last: it labels every test added above). `ctest -L unit` is the everyday loop: the gtest
# cases, the shader, lint and colour checks; `e2e` the CLI scripts, `blender` headless Blender, `slurm` the cluster.
get_directory_property(GALAXY_SCRIPTED_TESTS TESTS)
foreach(t ${GALAXY_SCRIPTED_TESTS})
  # The scripts that start from the shared synthetic galaxy (Fixture.Synth32).
  if(t MATCHES "^Cli\\.(Safety|Hostile)\\." OR t STREQUAL "Cli.FlybyAndGrade")
    set_tests_properties(${t} PROPERTIES FIXTURES_REQUIRED synth32
      ENVIRONMENT_MODIFICATION "GALAXYVDB_TEST_G32=set:${GALAXY_TEST_G32}")
  endif()
endforeach()
foreach(t ${GALAXY_SCRIPTED_TESTS})
  if(t MATCHES "^Blender\\.")
    set(label blender)
  elseif(t MATCHES "Slurm")
    set(label slurm)
  elseif(t MATCHES "^(Shaders|Lint|Color)\\." OR t IN_LIST GALAXY_SHARED_FIXTURE_SUITES)
    set(label unit)
  else()
    set(label e2e)
  endif()
  set_tests_properties(${t} PROPERTIES LABELS ${label})
endforeach()
