// The P table as a 1D float texture (MODEL.md §6), read by model.glsl.h through gx_ptable_fetch.
layout(binding = 1) uniform sampler1D gx_ptable_tex;
float gx_ptable_fetch(int i) { return texelFetch(gx_ptable_tex, i, 0).r; }
