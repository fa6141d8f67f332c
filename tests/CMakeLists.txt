# Tests: one directory per layer. Each adds its own gtest executables.
add_subdirectory(core)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(integration)
add_subdirectory(reliability)
add_subdirectory(load)
add_subdirectory(deploy)
add_subdirectory(fuzz)
