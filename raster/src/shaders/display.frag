// The viewer shows one layer of the float render: linear colours sRGB-encoded (the exact formula,
// as core::linearToSrgb), normals as 0.5 N + 0.5, depth scaled to [0, 1], object ids as hues.
in vec2 vScreen;
uniform sampler2D uLayer;
uniform usampler2D uObjectLayer;
uniform int uKind;        // 0 colour, 1 normal, 2 depth, 3 object, 4 uv
uniform float uDepthScale; // 1 / the largest depth expected
out vec4 oColor;

float encodeSrgb(float v) {
    v = clamp(v, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
}

void main() {
    vec3 rgb;
    if (uKind == 3) {
        uint id = texture(uObjectLayer, vScreen).r;
        // A golden-ratio hue walk: neighbouring ids get distinct colours; 0 (background) is black.
        float h = fract(float(id) * 0.618034);
        rgb = id == 0u ? vec3(0.0) : clamp(abs(fract(h + vec3(0.0, 2.0, 1.0) / 3.0) * 6.0 - 3.0) - 1.0, 0.0, 1.0);
    } else {
        vec4 v = texture(uLayer, vScreen);
        if (uKind == 1) {
            rgb = 0.5 * v.xyz + 0.5;
        } else if (uKind == 2) {
            rgb = vec3(1.0 - clamp(v.w * uDepthScale, 0.0, 1.0));
        } else if (uKind == 4) {
            rgb = vec3(fract(v.xy), 0.0);
        } else {
            rgb = vec3(encodeSrgb(v.r), encodeSrgb(v.g), encodeSrgb(v.b));
        }
    }
    oColor = vec4(rgb, 1.0);
}
