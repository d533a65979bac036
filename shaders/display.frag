// Display pass: exposure in scene-linear, then OpenColorIO's generated display/view transform
// (the function OCIODisplay, pasted in before this text by the loader from OCIO's GPU shader
// description). No hard-coded gamma.
uniform sampler2D u_linear; // the linear frame (possibly coarser than the viewport: bilinear upscale)
uniform vec2 u_viewport;
uniform float u_gain;
layout(location = 0) out vec4 o_color;

void main()
{
    vec4 c = texture(u_linear, gl_FragCoord.xy / u_viewport);
    o_color = OCIODisplay(vec4(c.rgb * u_gain, 1.0));
}
