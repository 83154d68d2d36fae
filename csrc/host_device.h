// C10_HOST_DEVICE for the shared kernel math.
//
// With torch's headers included first this is c10's own macro. Kernel files that include no torch
// header (so CI can compile them with plain nvcc) get the same definition here; c10 defines it with
// identical tokens, so either include order is fine.
#pragma once

#ifndef C10_HOST_DEVICE
#if defined(__CUDACC__) || defined(__HIPCC__)
#define C10_HOST_DEVICE __host__ __device__
#else
#define C10_HOST_DEVICE
#endif
#endif
