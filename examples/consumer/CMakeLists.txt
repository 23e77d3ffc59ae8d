# A project outside Cairn that uses the installed package (checked by scripts/check_consumer.sh).
cmake_minimum_required(VERSION 3.25)
project(CairnConsumer LANGUAGES CXX)
find_package(Cairn REQUIRED)
add_executable(cairn_consumer main.cc)
target_link_libraries(cairn_consumer PRIVATE cairn::factors)
