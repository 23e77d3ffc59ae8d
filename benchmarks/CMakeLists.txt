add_subdirectory(factors)
add_subdirectory(backend)
add_subdirectory(frontend)
add_subdirectory(sim)
