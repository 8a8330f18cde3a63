cmake_minimum_required(VERSION 3.18)
project(uavpursuit VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# No -ffast-math and no FMA contraction: trajectories must be bitwise reproducible (golden hashes).
# -fno-math-errno only lets sqrt compile to one instruction (results unchanged).
add_compile_options(-Wall -Wextra -ffp-contract=off -fno-math-errno)

option(UAVP_WITH_TORCH "Build the LibTorch learners (nn/, rl/)" ON)
option(UAVP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(UAVP_BUILD_BENCH "Build the Google Benchmark programs" ON)
# Studies over MPI ranks (`mpirun -np K uavpursuit experiment`, study/experiment_mpi.h): on when MPI is found.
option(UAVP_WITH_MPI "Build the experiment runner's MPI scheduler when MPI (libopenmpi-dev) is found" ON)
option(UAVP_PYTHON "Build the Python module (python/) when pybind11 and NumPy are found" ON)
# Integrity tooling (docs/integrity.md): scripts/sanitize.sh and scripts/fuzz.sh set these in their own build dirs.
option(UAVP_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(UAVP_FUZZ "Build the libFuzzer targets of fuzz/ (clang only)" OFF)
if(UAVP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(UAVP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "UAVP_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ "
                        "(scripts/fuzz.sh does; Debian packages clang and libclang-rt-dev)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only Boost.Math (report/stats.cc)
# SHA-256 of every file written and read back (common/integrity.h).
# zlib: the CRC-32 of a zip entry (an old policy file without checksum footer is checked entry by entry).
find_package(ZLIB)
if(NOT ZLIB_FOUND)
  message(FATAL_ERROR "zlib (CRC-32 of zip entries) not found: install zlib1g-dev (scripts/setup.sh)")
endif()
find_package(OpenSSL COMPONENTS Crypto)
if(NOT OpenSSL_FOUND)
  message(FATAL_ERROR "OpenSSL's libcrypto (SHA-256 for file checksums) not found: install libssl-dev "
                      "(scripts/setup.sh does)")
endif()

# ---- Python: found first so that every Python use (the module, its tests, the layering check) is the one
# interpreter Debian's pybind11/NumPy/pytest packages install for (not a pyenv or venv python3 on PATH).
set(UAVP_HAVE_PYTHON OFF)
if(UAVP_PYTHON)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the Python module and tests")
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
  if(Python3_FOUND AND Python3_NumPy_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 CONFIG QUIET)
  endif()
  if(pybind11_FOUND)
    set(UAVP_HAVE_PYTHON ON)
    # The libraries go into a shared module: position-independent code (set on uavp_core/uavp_learn below;
    # measured: no simulator slowdown, docs/performance.md). No semantic interposition keeps -fPIC code as
    # inlinable as the executables' default -fPIE code.
    add_compile_options(-fno-semantic-interposition)
  else()
    message(STATUS "Python module off: needs pybind11-dev, python3-dev and python3-numpy (scripts/setup.sh)")
  endif()
endif()

# ---- core: common, config, sim, env, policy, eval, report (no LibTorch) ----
file(GLOB UAVP_CORE_SRC CONFIGURE_DEPENDS
  src/uavpursuit/common/*.cc src/uavpursuit/config/*.cc src/uavpursuit/sim/*.cc
  src/uavpursuit/env/*.cc src/uavpursuit/policy/*.cc src/uavpursuit/eval/*.cc
  src/uavpursuit/report/*.cc src/uavpursuit/replay/*.cc src/uavpursuit/study/*.cc)
# study/: the directory layout, the report and the demo are core; the experiment runner trains (LibTorch).
list(FILTER UAVP_CORE_SRC EXCLUDE REGEX "/study/experiment(_mpi)?\\.cc$")
# The replay viewer's own files (web/viewer/) compiled in (replay/assets.h); three.js is found at run time.
set(UAVP_VIEWER_FILES ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer/replay.html ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer/replay.css
    ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer/replay.js)
set(UAVP_VIEWER_SRC ${CMAKE_BINARY_DIR}/generated/uavpursuit/replay_assets.cc)
add_custom_command(OUTPUT ${UAVP_VIEWER_SRC}
  COMMAND ${CMAKE_COMMAND} -DOUT=${UAVP_VIEWER_SRC}
          "-DENTRIES=kViewerHtml=${CMAKE_CURRENT_SOURCE_DIR}/web/viewer/replay.html|kViewerCss=${CMAKE_CURRENT_SOURCE_DIR}/web/viewer/replay.css|kViewerJs=${CMAKE_CURRENT_SOURCE_DIR}/web/viewer/replay.js"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${UAVP_VIEWER_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_text.cmake
  COMMENT "Embedding the replay viewer (web/viewer/)" VERBATIM)
add_library(uavp_core STATIC ${UAVP_CORE_SRC} ${UAVP_VIEWER_SRC})
set_target_properties(uavp_core PROPERTIES POSITION_INDEPENDENT_CODE ${UAVP_HAVE_PYTHON})
target_include_directories(uavp_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(uavp_core PUBLIC Eigen3::Eigen yaml-cpp nlohmann_json::nlohmann_json Threads::Threads)
target_link_libraries(uavp_core PRIVATE Boost::headers OpenSSL::Crypto ZLIB::ZLIB)
target_compile_definitions(uavp_core PUBLIC UAVP_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# The source revision, stamped at every build (common/build_info.h): results record the binary that made them.
set(UAVP_REVISION_HEADER ${CMAKE_BINARY_DIR}/generated/uavpursuit/build_revision.h)
add_custom_target(uavp_revision
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_CURRENT_SOURCE_DIR} -DOUT=${UAVP_REVISION_HEADER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/build_revision.cmake
  BYPRODUCTS ${UAVP_REVISION_HEADER})
add_dependencies(uavp_core uavp_revision)
target_include_directories(uavp_core PRIVATE ${CMAKE_BINARY_DIR}/generated)
# Methods register themselves at static initialisation (policy/registry.h): link the libraries whole so no
# registering object file is dropped for having no other referenced symbol.
set(UAVP_CORE "$<LINK_LIBRARY:WHOLE_ARCHIVE,uavp_core>")

# ---- learning: nn, rl, study (LibTorch) ----
set(UAVP_HAVE_TORCH OFF)
if(UAVP_WITH_TORCH)
  find_package(Torch QUIET)
  file(GLOB UAVP_LEARN_SRC CONFIGURE_DEPENDS src/uavpursuit/nn/*.cc src/uavpursuit/rl/*.cc
       src/uavpursuit/study/experiment.cc src/uavpursuit/study/experiment_mpi.cc)
  if(Torch_FOUND AND UAVP_LEARN_SRC)
    set(UAVP_HAVE_TORCH ON)
    add_library(uavp_learn STATIC ${UAVP_LEARN_SRC})
    set_target_properties(uavp_learn PROPERTIES POSITION_INDEPENDENT_CODE ${UAVP_HAVE_PYTHON})
    target_link_libraries(uavp_learn PUBLIC ${UAVP_CORE} ${TORCH_LIBRARIES})
    set(UAVP_LEARN "$<LINK_LIBRARY:WHOLE_ARCHIVE,uavp_learn>")
    target_compile_definitions(uavp_learn PUBLIC UAVP_HAVE_TORCH=1)
    # Torch headers are noisy; keep our warnings meaningful.
    target_compile_options(uavp_learn PRIVATE -Wno-unused-parameter)
    # <torch/torch.h> dominates every learning file's compile time: parse it once.
    target_precompile_headers(uavp_learn PRIVATE <torch/torch.h>)
    # MPI's C API, used by study/experiment_mpi.cc only (its define and headers stay off the other files).
    set(UAVP_HAVE_MPI OFF)
    if(UAVP_WITH_MPI)
      set(MPI_CXX_SKIP_MPICXX ON)  # the C API only (no deprecated C++ bindings)
      find_package(MPI COMPONENTS CXX QUIET)
      if(MPI_CXX_FOUND)
        set(UAVP_HAVE_MPI ON)
        set_source_files_properties(src/uavpursuit/study/experiment_mpi.cc PROPERTIES
          COMPILE_DEFINITIONS UAVP_HAVE_MPI=1 INCLUDE_DIRECTORIES "${MPI_CXX_INCLUDE_DIRS}"
          SKIP_PRECOMPILE_HEADERS ON)
        target_link_libraries(uavp_learn PUBLIC ${MPI_CXX_LIBRARIES})
      else()
        message(STATUS "MPI not found: `experiment` runs in one process only (libopenmpi-dev, scripts/setup.sh)")
      endif()
    endif()
  else()
    message(WARNING "LibTorch not found: building the core only (no train, no learned policies)")
  endif()
endif()

# ---- the one binary ----
file(GLOB UAVP_APP_SRC CONFIGURE_DEPENDS apps/*.cc)
add_executable(uavpursuit ${UAVP_APP_SRC})
target_link_libraries(uavpursuit PRIVATE CLI11::CLI11)
target_include_directories(uavpursuit PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
if(UAVP_HAVE_TORCH)
  target_link_libraries(uavpursuit PRIVATE ${UAVP_LEARN})  # brings the core (once: it is whole-archived)
else()
  target_link_libraries(uavpursuit PRIVATE ${UAVP_CORE})
endif()
set_target_properties(uavpursuit PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# ---- the Python module (python/): build/python is an importable package directory ----
if(UAVP_HAVE_PYTHON)
  pybind11_add_module(uavpursuit_ext MODULE python/bindings.cc)
  set_target_properties(uavpursuit_ext PROPERTIES OUTPUT_NAME _core
                        LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/uavpursuit)
  target_include_directories(uavpursuit_ext PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # The project's libraries stay private to the module (no clash with another extension's symbols).
  target_link_options(uavpursuit_ext PRIVATE -Wl,--exclude-libs,ALL)
  if(UAVP_HAVE_TORCH)
    target_link_libraries(uavpursuit_ext PRIVATE ${UAVP_LEARN})
    target_compile_options(uavpursuit_ext PRIVATE -Wno-unused-parameter)
  else()
    target_link_libraries(uavpursuit_ext PRIVATE ${UAVP_CORE})
  endif()
  file(GLOB UAVP_PY_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/uavpursuit/*.py)
  set(UAVP_PY_OUT)
  foreach(f ${UAVP_PY_SRC})
    get_filename_component(n ${f} NAME)
    set(o ${CMAKE_BINARY_DIR}/python/uavpursuit/${n})
    add_custom_command(OUTPUT ${o} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${o} DEPENDS ${f})
    list(APPEND UAVP_PY_OUT ${o})
  endforeach()
  add_custom_target(uavpursuit_py ALL DEPENDS ${UAVP_PY_OUT})
  add_dependencies(uavpursuit_ext uavpursuit_py)
endif()

# ---- tests ----
if(UAVP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB UAVP_CORE_TEST_SRC CONFIGURE_DEPENDS
    tests/common/*_test.cc tests/config/*_test.cc tests/sim/*_test.cc tests/env/*_test.cc
    tests/policy/*_test.cc tests/eval/*_test.cc tests/report/*_test.cc tests/replay/*_test.cc
    tests/study/robustness_test.cc)
  add_executable(core_tests ${UAVP_CORE_TEST_SRC})
  target_link_libraries(core_tests PRIVATE ${UAVP_CORE} GTest::gtest_main)
  gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS core)
  if(UAVP_HAVE_TORCH)
    file(GLOB UAVP_LEARN_TEST_SRC CONFIGURE_DEPENDS tests/nn/*_test.cc tests/rl/*_test.cc tests/study/*_test.cc)
    list(FILTER UAVP_LEARN_TEST_SRC EXCLUDE REGEX "/study/robustness_test\\.cc$")  # core (core_tests)
    if(UAVP_LEARN_TEST_SRC)
      add_executable(learn_tests ${UAVP_LEARN_TEST_SRC})
      target_link_libraries(learn_tests PRIVATE ${UAVP_LEARN} GTest::gtest_main)
      target_precompile_headers(learn_tests REUSE_FROM uavp_learn)
      # The reused header was compiled -fPIC when the libraries are (Python module): compile alike.
      if(UAVP_HAVE_PYTHON)
        target_compile_options(learn_tests PRIVATE -fPIC)
      endif()
      gtest_discover_tests(learn_tests DISCOVERY_TIMEOUT 120 PROPERTIES LABELS learn)
    endif()
  endif()
  # No folder of src/uavpursuit includes one that includes it back (docs/design.md "Architecture").
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME layering COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_layering.py
                                   ${CMAKE_CURRENT_SOURCE_DIR}/src/uavpursuit)
    set_tests_properties(layering PROPERTIES LABELS core)
  endif()
  # Python API tests (pytest, label python): one ctest per file; absent when the module or pytest is.
  if(UAVP_HAVE_PYTHON)
    execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest" RESULT_VARIABLE uavp_no_pytest
                    OUTPUT_QUIET ERROR_QUIET)
    if(uavp_no_pytest)
      message(STATUS "Python tests off: ${Python3_EXECUTABLE} has no pytest (python3-pytest, scripts/setup.sh)")
    else()
      file(GLOB UAVP_PY_TESTS CONFIGURE_DEPENDS tests/python/test_*.py)
      set(uavp_py_bin $<TARGET_FILE:uavpursuit>)
      set(uavp_py_preload "")
      if(UAVP_SANITIZE)
        # A sanitized extension module needs the ASan runtime loaded first into the (uninstrumented)
        # interpreter; the CLI the tests spawn links its own, so it runs through a wrapper without the preload.
        if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
          set(uavp_asan_rt_name libclang_rt.asan-${CMAKE_SYSTEM_PROCESSOR}.so)
        else()
          set(uavp_asan_rt_name libasan.so)
        endif()
        execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${uavp_asan_rt_name}
                        OUTPUT_VARIABLE uavp_asan_rt OUTPUT_STRIP_TRAILING_WHITESPACE)
        file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/uavpursuit_no_preload.sh
             CONTENT "#!/bin/sh\nexec env -u LD_PRELOAD $<TARGET_FILE:uavpursuit> \"$@\"\n"
             FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
        set(uavp_py_bin ${CMAKE_BINARY_DIR}/uavpursuit_no_preload.sh)
        set(uavp_py_preload ";LD_PRELOAD=${uavp_asan_rt}")
      endif()
      foreach(t ${UAVP_PY_TESTS})
        get_filename_component(n ${t} NAME_WE)
        add_test(NAME python.${n} COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t})
        set_tests_properties(python.${n} PROPERTIES LABELS python ENVIRONMENT
          "PYTHONPATH=${CMAKE_BINARY_DIR}/python;UAVP_BIN=${uavp_py_bin};UAVP_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}${uavp_py_preload}")
      endforeach()
    endif()
  endif()
  # CLI tests drive the real binary (bad input -> exit 2, eval JSON determinism, plots).
  file(GLOB UAVP_APP_TESTS CONFIGURE_DEPENDS tests/apps/*.sh)
  foreach(t ${UAVP_APP_TESTS})
    get_filename_component(n ${t} NAME_WE)
    add_test(NAME cli.${n} COMMAND bash ${t} $<TARGET_FILE:uavpursuit> ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(cli.${n} PROPERTIES LABELS cli)
  endforeach()
  # The experiment runner on MPI (tests/study/mpi_experiment.sh): one process vs `mpirun -np 3` identical, a
  # killed rank and its resumed rerun, the study lock, bad input; skipped (77) without mpirun or an MPI build.
  add_test(NAME mpi.experiment COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/study/mpi_experiment.sh
                                       $<TARGET_FILE:uavpursuit> ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(mpi.experiment PROPERTIES LABELS mpi SKIP_RETURN_CODE 77 TIMEOUT 300)
  # The replay in a real browser (tests/web/): Debian's chromium driven by playwright-core (web/node_modules);
  # skipped (exit 77) with a message when either is missing. scripts/setup.sh installs both.
  add_test(NAME browser.replay COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/web/replay_browser.sh
                                       $<TARGET_FILE:uavpursuit> ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(browser.replay PROPERTIES LABELS browser SKIP_RETURN_CODE 77 TIMEOUT 120)
endif()

if(UAVP_FUZZ)
  add_subdirectory(fuzz)
endif()

# ---- benchmarks ----
if(UAVP_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_executable(sim_bench bench/sim_bench.cc)
    target_link_libraries(sim_bench PRIVATE ${UAVP_CORE} benchmark::benchmark)
  endif()
  if(UAVP_HAVE_TORCH)
    # Decentralized vs single-pass BRNN-RL actor inference (rl/bench.h MeasureBrnnInference).
    add_executable(comm_bench bench/comm_bench.cc)
    target_link_libraries(comm_bench PRIVATE ${UAVP_LEARN})
  endif()
endif()
