# The compiled control period of pinadapt, against the Pinocchio, eigenpy and Boost.Python
# of the installed `pin` wheel (python -m cmeel cmake gives their prefix).
cmake_minimum_required(VERSION 3.18)
project(pinadapt_compiled LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# No -march=native: Eigen's alignment would change the layout of the wheel's Model and Data.

find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
  OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
list(APPEND CMAKE_PREFIX_PATH "${CMEEL_PREFIX}")
find_package(pinocchio REQUIRED)
find_package(eigenpy REQUIRED)

Python_add_library(_period MODULE WITH_SOABI src/period.cpp src/mirror.cpp src/natural.cpp src/plant.cpp
  src/bindings.cpp)
target_link_libraries(_period PRIVATE pinocchio::pinocchio_default eigenpy::eigenpy)
target_compile_definitions(_period PRIVATE PINADAPT_PINOCCHIO_VERSION="${pinocchio_VERSION}")
# pin's libraries from beside the installed package (site-packages/cmeel.prefix/lib), not
# from the build machine's path: the wheel works in any venv that has the same pin.
set_target_properties(_period PROPERTIES INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib")
install(TARGETS _period DESTINATION pinadapt_compiled)
