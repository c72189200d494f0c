// The one list of types the core's templates are made for (internal): each file that defines
// templates instantiates them by handing a macro of its own to these.
#pragma once

// The working precisions of a grid or a transform
#define FVR_FOR_EACH_PRECISION(X) X(float) X(double)
// A working precision with a voxel or pixel type
#define FVR_FOR_EACH_PRECISION_AND_DATA(X) \
  X(float, float) X(float, double) X(double, float) X(double, double)
