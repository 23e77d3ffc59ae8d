add_subdirectory(factors)
