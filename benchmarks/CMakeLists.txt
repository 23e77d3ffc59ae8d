add_subdirectory(factors)
add_subdirectory(backend)
