#pragma once
// CLIP's image preprocessing, as trained: torchvision Resize(size) with
// bicubic interpolation on a PIL image (the shorter side to `size`, the longer
// to int(size * long / short)), CenterCrop(size), ToTensor, Normalize with
// CLIP's mean and std. The resize reproduces Pillow's resampling exactly:
// separable bicubic (a = -0.5) with the kernel widened by the scale when
// shrinking (antialiasing), 8-bit fixed-point coefficients, horizontal pass
// then vertical pass, each rounded and clipped to 8 bits.
#include <vector>

#include "openplace/io/png.h"

namespace openplace {

// Pillow's Image.resize(size, Image.BICUBIC) of an 8-bit image (1 or 3 channels).
Image8 ResizeBicubicLikePillow(const Image8& image, int width, int height);

// CLIP pixel values, channel-major [3][size][size]. Grey images are repeated
// over the three channels.
std::vector<float> ClipPreprocess(const Image8& image, int size);

}  // namespace openplace
