# The backstepping sliding-mode controller: uses models.
quadsim_library(controllers backstepping_smc.cpp boundary_layer.cpp reaching_law.cpp)
target_link_libraries(quadsim_controllers PUBLIC quadsim::models PRIVATE Eigen3::Eigen)
quadsim_install_headers(controllers)
