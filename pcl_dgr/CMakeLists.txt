# The library is built in rooms whose dependencies point one way:
#   registration (PCL-facing classes) -> core (DGR math, Eigen only) -> sparse (engine, Eigen only)
#   frontend (voxels, FPFH, matching; PCL), io (files; PCL), synth (scene generator), train.
# sparse and core know nothing of PCL; they are object libraries so that their tests build without it.
# Two installed libraries: pcl_dgr::pcl_dgr, the runtime a PCL user links (registration, core,
# frontend, io, sparse inference, the embedded model), and pcl_dgr::training (synth, train, the
# optimisers), which links the runtime. Symbols are hidden unless a public header declares them
# (pcl_dgr/export.h).

set(PCL_DGR_INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include)

function(pcl_dgr_room_defaults target)
  target_compile_options(${target} PRIVATE ${PCL_DGR_WARNINGS})
  set_target_properties(${target} PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PCL_DGR_INCLUDE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC Eigen3::Eigen)
  if(PCL_DGR_USE_OPENMP)
    target_link_libraries(${target} PUBLIC OpenMP::OpenMP_CXX)
  endif()
endfunction()

include(src/sparse/sources.cmake)   # sets PCL_DGR_SPARSE_SOURCES
include(src/core/sources.cmake)     # sets PCL_DGR_CORE_SOURCES
include(src/synth/sources.cmake)    # sets PCL_DGR_SYNTH_SOURCES
include(src/evaluation/sources.cmake) # sets PCL_DGR_EVALUATION_SOURCES

# An object library per PCL-free room.
foreach(room sparse sparse_training core synth evaluation)
  string(TOUPPER ${room} _room)
  add_library(pcl_dgr_${room} OBJECT ${PCL_DGR_${_room}_SOURCES})
  pcl_dgr_room_defaults(pcl_dgr_${room})
endforeach()
target_link_libraries(pcl_dgr_core PUBLIC pcl_dgr_sparse)
target_link_libraries(pcl_dgr_evaluation PUBLIC pcl_dgr_core)
target_link_libraries(pcl_dgr_sparse_training PUBLIC pcl_dgr_sparse)

include(src/frontend/sources.cmake) # sets PCL_DGR_FRONTEND_SOURCES
include(src/io/sources.cmake)       # sets PCL_DGR_IO_SOURCES
include(src/registration/sources.cmake) # sets PCL_DGR_REGISTRATION_SOURCES
include(src/train/sources.cmake)    # sets PCL_DGR_TRAIN_SOURCES
include(src/multiway/sources.cmake) # sets PCL_DGR_MULTIWAY_SOURCES

add_library(pcl_dgr SHARED
  src/version.cpp
  $<TARGET_OBJECTS:pcl_dgr_sparse>
  $<TARGET_OBJECTS:pcl_dgr_core>
  $<TARGET_OBJECTS:pcl_dgr_evaluation>
  ${PCL_DGR_FRONTEND_SOURCES}
  ${PCL_DGR_IO_SOURCES}
  ${PCL_DGR_REGISTRATION_SOURCES})
add_library(pcl_dgr::pcl_dgr ALIAS pcl_dgr)
pcl_dgr_room_defaults(pcl_dgr)
set_target_properties(pcl_dgr PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_compile_definitions(pcl_dgr PRIVATE PCL_DGR_VERSION="${PROJECT_VERSION}")
target_include_directories(pcl_dgr SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_link_libraries(pcl_dgr PUBLIC
  pcl_common pcl_kdtree pcl_search pcl_sample_consensus)

# The trained default models are embedded in the library (and installed beside it), so that
# DGRRegistration and FCGFEstimation work the moment they are built.
function(pcl_dgr_embed_model file symbol what definition)
  set(PCL_DGR_EMBED_FILE "${file}")
  set(PCL_DGR_EMBED_SYMBOL "${symbol}")
  set(PCL_DGR_EMBED_WHAT "${what}")
  set(generated ${CMAKE_CURRENT_BINARY_DIR}/${symbol}.c)
  configure_file(src/registration/embedded_model.c.in ${generated} @ONLY)
  set_source_files_properties(${generated} PROPERTIES OBJECT_DEPENDS "${file}")
  target_sources(pcl_dgr PRIVATE ${generated})
  target_compile_definitions(pcl_dgr PRIVATE ${definition})
  install(FILES "${file}" DESTINATION ${CMAKE_INSTALL_DATADIR}/pcl_dgr/models)
  message(STATUS "pcl_dgr: embedding ${file}")
endfunction()
set(PCL_DGR_DEFAULT_MODEL "${PROJECT_SOURCE_DIR}/models/default_inlier_model.pdgr" CACHE FILEPATH
    "Model file embedded as the default 6D inlier network")
if(EXISTS "${PCL_DGR_DEFAULT_MODEL}")
  pcl_dgr_embed_model("${PCL_DGR_DEFAULT_MODEL}" pcl_dgr_embedded_model "the 6D inlier network"
                      PCL_DGR_HAVE_EMBEDDED_MODEL)
else()
  message(WARNING "pcl_dgr: no default model at ${PCL_DGR_DEFAULT_MODEL}; DGRRegistration will use the safeguard only")
endif()
set(PCL_DGR_FCGF_MODEL "${PROJECT_SOURCE_DIR}/models/default_fcgf_model.pdgr" CACHE FILEPATH
    "Model file embedded as the FCGF descriptor network")
if(EXISTS "${PCL_DGR_FCGF_MODEL}")
  pcl_dgr_embed_model("${PCL_DGR_FCGF_MODEL}" pcl_dgr_embedded_fcgf_model "the FCGF descriptor network"
                      PCL_DGR_HAVE_EMBEDDED_FCGF_MODEL)
else()
  message(STATUS "pcl_dgr: no FCGF model at ${PCL_DGR_FCGF_MODEL}; FCGFEstimation needs setModel()")
endif()

# The training component: synthetic data, the trainer, the optimisers.
add_library(pcl_dgr_training SHARED
  $<TARGET_OBJECTS:pcl_dgr_sparse_training>
  $<TARGET_OBJECTS:pcl_dgr_synth>
  ${PCL_DGR_TRAIN_SOURCES})
add_library(pcl_dgr::training ALIAS pcl_dgr_training)
pcl_dgr_room_defaults(pcl_dgr_training)
set_target_properties(pcl_dgr_training PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME training
  # RUNPATH is not inherited from the executable: the installed training library must find the
  # runtime library that sits beside it on its own.
  INSTALL_RPATH "$ORIGIN")
target_link_libraries(pcl_dgr_training PUBLIC pcl_dgr)

# The multiway component: many fragments, pairwise DGR and a robust pose graph solved with Ceres.
# A library of its own so that pairwise users neither link nor load Ceres (start-up time).
add_library(pcl_dgr_multiway SHARED ${PCL_DGR_MULTIWAY_SOURCES})
add_library(pcl_dgr::multiway ALIAS pcl_dgr_multiway)
pcl_dgr_room_defaults(pcl_dgr_multiway)
set_target_properties(pcl_dgr_multiway PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME multiway INSTALL_RPATH "$ORIGIN")
target_link_libraries(pcl_dgr_multiway PUBLIC pcl_dgr PRIVATE Ceres::ceres)
# Debian's Ceres is a static archive: keep the template instances it brings (std::thread over its
# thread pool) out of our exported symbols.
target_link_options(pcl_dgr_multiway PRIVATE "LINKER:--exclude-libs,ALL")

install(TARGETS pcl_dgr pcl_dgr_training pcl_dgr_multiway EXPORT pcl_dgrTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

pcl_dgr_allow_eigen_svd_false_positive(src/registration/dgr_registration.cpp)
