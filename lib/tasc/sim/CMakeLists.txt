# The kinematic world, task checks, simulated users and the replay engine (issue 6).
# Depends on the graph builder (in-process oracle graphs), the methods (assist) and the synthetic
# object library (meshes and valid grasps of ground-truth objects).
find_package(yaml-cpp REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(NLopt REQUIRED)
tasc_module(NAME sim DEPS tasc::assist tasc::robot tasc::graph tasc::metrics tasc::synth tasc::trace tasc::grasp
            PRIVATE_DEPS spdlog::spdlog yaml-cpp OpenSSL::Crypto NLopt::nlopt)
