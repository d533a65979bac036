# Wraps shaders/model.glsl.h in a GLSL 4.50 fragment shader that calls every function, and validates
# it with glslangValidator (the header must compile as GLSL as well as C++).
file(READ ${SHADER_DIR}/model.glsl.h MODEL)
file(WRITE ${OUT} "#version 450
#define GX_GLSL
layout(binding = 1) uniform sampler1D gx_ptable_tex;
float gx_ptable_fetch(int i) { return texelFetch(gx_ptable_tex, i, 0).r; }
${MODEL}
layout(std140, binding = 0) uniform ModelBlock { GxModel model; };
layout(location = 0) in vec2 kappa_L;
layout(location = 0) out vec4 color;
void main()
{
    vec3 T = vec3(1.0);
    vec3 L = vec3(0.0);
    gx_march_sample(kappa_L.x, kappa_L.y, 0.25, model, T, L);
    if (gx_max_transmittance(T) < 1e-4) discard;
    color = vec4(L, gx_phi(kappa_L.x));
}
")
execute_process(COMMAND ${VALIDATOR} ${OUT} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "glslangValidator failed on the model header (${rc}):\n${out}${err}")
endif()
message(STATUS "model.glsl.h validates as GLSL 4.50")
