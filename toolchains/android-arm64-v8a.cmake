# Android, 64-bit ARM (arm64-v8a), through the NDK's own toolchain file.
#
#   export ANDROID_NDK=/path/to/android-ndk-r26d        # or -DANDROID_NDK=...
#   cmake -S . -B build-android --toolchain toolchains/android-arm64-v8a.cmake \
#         [-DANDROID_PLATFORM=android-29] -DOpenCV_DIR=.../OpenCV-android-sdk/sdk/native/jni ...
#
# It picks the ABI and a default API level (26, Android 8.0: the first with
# AHardwareBuffer and a stable AImageReader for camera frames), then hands over
# to ${ANDROID_NDK}/build/cmake/android.toolchain.cmake, which sets the
# compilers, the sysroot and the find modes. Debian has no NDK package, so this
# file is checked here only for its error path; README.md beside it says what an
# Android build needs besides (OpenCV's Android SDK, zstd, the header-only deps)
# and why flatc still comes from the host.

if(NOT ANDROID_NDK AND DEFINED ENV{ANDROID_NDK} AND NOT "$ENV{ANDROID_NDK}" STREQUAL "")
  set(ANDROID_NDK "$ENV{ANDROID_NDK}")
endif()
if(NOT ANDROID_NDK)
  message(FATAL_ERROR
    "toolchains/android-arm64-v8a.cmake: set ANDROID_NDK to the Android NDK's folder, "
    "in the environment (export ANDROID_NDK=/path/to/android-ndk-r26d) or on the command "
    "line (-DANDROID_NDK=/path/to/android-ndk-r26d). The NDK is not a Debian package; "
    "download it from Android's developer site.")
endif()
if(NOT EXISTS "${ANDROID_NDK}/build/cmake/android.toolchain.cmake")
  message(FATAL_ERROR
    "toolchains/android-arm64-v8a.cmake: ANDROID_NDK is '${ANDROID_NDK}', but "
    "'${ANDROID_NDK}/build/cmake/android.toolchain.cmake' does not exist: point ANDROID_NDK "
    "at the NDK's top folder (the one holding build/, toolchains/ and source.properties).")
endif()
# try_compile projects read this file again without the cache: pass it on.
set(ANDROID_NDK "${ANDROID_NDK}" CACHE PATH "Android NDK folder")
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES ANDROID_NDK)

set(ANDROID_ABI arm64-v8a)
if(NOT ANDROID_PLATFORM)
  set(ANDROID_PLATFORM android-26)
endif()

include("${ANDROID_NDK}/build/cmake/android.toolchain.cmake")
