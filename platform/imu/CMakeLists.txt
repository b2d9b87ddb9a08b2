# Linux IIO accelerometer (sysfs and the buffered character device) and kapture
# records_accelerometer.txt replay.
vloc_platform_library(vloc_platform_imu SOURCES iio_accelerometer.cc kapture_imu.cc
  LIBS vloc_platform)
