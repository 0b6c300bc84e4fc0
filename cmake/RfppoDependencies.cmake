# Third-party dependencies of rfppo_core, all from Debian packages.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GDAL CONFIG QUIET)
if(NOT GDAL_FOUND)
  find_package(GDAL 3.0 REQUIRED)  # CMake's own FindGDAL module
endif()
find_package(Threads REQUIRED)

# OMPL 1.5.2 as packaged by Debian defines variables only (OMPL_INCLUDE_DIRS, OMPL_LIBRARIES),
# and its library list names Boost .so files and a bare `ode`. Wrap it in one imported target.
find_package(ompl REQUIRED)
if(NOT TARGET rfppo::ompl)
  add_library(rfppo::ompl INTERFACE IMPORTED)
  set(_rfppo_ompl_libs "")
  foreach(_lib IN LISTS OMPL_LIBRARIES)
    if(_lib STREQUAL "ode")
      find_library(RFPPO_ODE_LIBRARY NAMES ode)
      if(RFPPO_ODE_LIBRARY)
        list(APPEND _rfppo_ompl_libs "${RFPPO_ODE_LIBRARY}")
      endif()
    elseif(_lib)
      list(APPEND _rfppo_ompl_libs "${_lib}")
    endif()
  endforeach()
  set_target_properties(rfppo::ompl PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${OMPL_INCLUDE_DIRS}"
    INTERFACE_LINK_LIBRARIES "${_rfppo_ompl_libs}")
  message(STATUS "rfppo: OMPL ${OMPL_VERSION} wrapped as rfppo::ompl")
endif()
