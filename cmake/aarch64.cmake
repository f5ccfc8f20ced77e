# Cross build for ARM64 (aarch64) Linux with Debian's cross compiler and multiarch arm64
# libraries (/usr/lib/aarch64-linux-gnu); tests run under qemu-user. scripts/test-arm64.
#   cmake -S . -B build-arm64 -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64.cmake
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
# Libraries and their CMake packages: the arm64 ones only; headers (Eigen, JSON, CLI11 are
# header-only and architecture-independent) from the host's /usr/include and /usr/share.
set(CMAKE_IGNORE_PATH /usr/lib/x86_64-linux-gnu /usr/lib/x86_64-linux-gnu/cmake)
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig)
# Test executables (and gtest_discover_tests) run through qemu-user with the multiarch arm64
# loader and libraries (libc6:arm64 in /lib/aarch64-linux-gnu): `-L /`, never the cross
# toolchain's sysroot /usr/aarch64-linux-gnu. Its ld.so (libc6-arm64-cross, 2.36-8cross1 in
# Debian 12) would load the multiarch libc.so.6 (2.36-9+deb12u*), and then the first
# pthread_create, or a forked child, loops forever walking glibc's thread-stack lists, kept in
# ld.so's data that the two builds do not agree on (docs/arm64.md).
find_program(TG_QEMU_AARCH64 qemu-aarch64 REQUIRED)
if(NOT EXISTS /lib/ld-linux-aarch64.so.1)
  message(FATAL_ERROR "cmake/aarch64.cmake: /lib/ld-linux-aarch64.so.1 is missing (install libc6:arm64)")
endif()
set(CMAKE_CROSSCOMPILING_EMULATOR ${TG_QEMU_AARCH64} -L /)
# Debian's liblo-dev cannot be installed for two architectures at once (installing the arm64
# one removes the amd64 one), so a cross build uses the arm64 run-time library (liblo7:arm64)
# with the host's headers (liblo-dev, endian-neutral), through a .pc file made in the build
# tree (once: this file is read again by each try_compile, in a scratch directory).
set(TG_ARM64_LO /usr/lib/aarch64-linux-gnu/liblo.so.7)
get_property(tg_in_try_compile GLOBAL PROPERTY IN_TRY_COMPILE)
if(NOT tg_in_try_compile AND NOT EXISTS /usr/lib/aarch64-linux-gnu/pkgconfig/liblo.pc
   AND EXISTS ${TG_ARM64_LO} AND EXISTS /usr/include/lo/lo.h)
  set(tg_lo_dir ${CMAKE_BINARY_DIR}/aarch64-liblo)
  file(MAKE_DIRECTORY ${tg_lo_dir}/pkgconfig)
  file(CREATE_LINK ${TG_ARM64_LO} ${tg_lo_dir}/liblo.so SYMBOLIC)
  file(WRITE ${tg_lo_dir}/pkgconfig/liblo.pc
       "Name: liblo\nDescription: liblo7:arm64 with the host's headers\nVersion: 0.31\n"
       "Libs: -L${tg_lo_dir} -llo -lpthread\nCflags: -I/usr/include\n")
  set(ENV{TG_ARM64_LO_PKGCONFIG} ${tg_lo_dir}/pkgconfig)
endif()
if(DEFINED ENV{TG_ARM64_LO_PKGCONFIG})
  set(ENV{PKG_CONFIG_LIBDIR} $ENV{PKG_CONFIG_LIBDIR}:$ENV{TG_ARM64_LO_PKGCONFIG})
endif()
