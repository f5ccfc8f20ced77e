# A standalone program using the installed library (not part of the main build):
#   cmake -S examples/wav_to_bvh -B /tmp/wav_to_bvh -DCMAKE_PREFIX_PATH=PREFIX
#   cmake --build /tmp/wav_to_bvh && /tmp/wav_to_bvh/wav_to_bvh model.safetensors speech.wav out.bvh
cmake_minimum_required(VERSION 3.22)
project(wav_to_bvh LANGUAGES CXX)

find_package(transgesture REQUIRED)  # brings C++20 with it (std::span in the header)

add_executable(wav_to_bvh main.cpp)
target_link_libraries(wav_to_bvh PRIVATE transgesture::infer)
