# Time integrators for any OdeSystem: nothing of ours below them.
quadsim_library(integrators integrator.cpp session.cpp registry.cpp cvode_integrator.cpp rk45_integrator.cpp
  rk4_integrator.cpp root_location.cpp cvode_kernels.cpp)
set(sundials_static)
if(TARGET SUNDIALS::cvode_static AND TARGET SUNDIALS::nvecserial_static AND TARGET SUNDIALS::sunmatrixdense_static
   AND TARGET SUNDIALS::sunlinsoldense_static)
  set(sundials_static SUNDIALS::cvode_static SUNDIALS::nvecserial_static SUNDIALS::sunmatrixdense_static
                      SUNDIALS::sunlinsoldense_static)
endif()
quadsim_static_for_executables(sundials "${sundials_static}"
  "SUNDIALS::cvode_shared;SUNDIALS::nvecserial_shared;SUNDIALS::sunmatrixdense_shared;SUNDIALS::sunlinsoldense_shared")
target_link_libraries(quadsim_integrators PRIVATE ${sundials} Boost::headers)

# The standard IVP test problems: for the tests and ivp_testset, not the engine.
quadsim_library(ivp_problems testset/problems.cpp testset/solve.cpp)
target_link_libraries(quadsim_ivp_problems PUBLIC quadsim::integrators)
# Both libraries' headers (testset/ included).
quadsim_install_headers(integrators)
