"""GLSL 3.30 sources.

SOLID draws every shaded mesh: unit primitives instanced per geom (position, rotation
columns, scale, colour per instance) and the static drums (one identity instance).  It is
compiled once per pass (``solid_sources``): LIT shading per pixel (the drums, drawn once
per camera), VLIT shading per vertex (the moving body and mallets), SHADOW (squashed onto the floor
along the key light, drawn as opaque darkened floor), FLAT unlit colour for markers, and
the FLOOR with its grid.

TRAIL expands a polyline into a ribbon of constant pixel width in clip space, so thin
trails stay visible at any distance.

OVERLAY draws a text texture at a pixel rectangle.
"""

_LIGHTING = """
uniform vec3 u_eye;
uniform vec3 u_key_dir;
uniform vec3 u_fill_dir;
uniform vec3 u_sky;
uniform vec3 u_ground;
uniform float u_key;
uniform float u_fill;
uniform float u_specular;
uniform float u_shininess;
vec3 shade(vec3 base, vec3 N, vec3 world) {
    vec3 V = normalize(u_eye - world);
    if (dot(N, V) < 0.0) N = -N;  // two-sided: open meshes (heads, hoops) seen from below
    vec3 K = normalize(u_key_dir);
    vec3 F = normalize(u_fill_dir);
    vec3 hemi = mix(u_ground, u_sky, 0.5 + 0.5 * N.z);
    float kd = max(dot(N, K), 0.0);
    float fd = max(dot(N, F), 0.0);
    float sp = kd > 0.0 ? pow(max(dot(N, normalize(K + V)), 0.0), u_shininess) * u_specular : 0.0;
    return base * (hemi + u_key * kd + u_fill * fd) + vec3(sp);
}
"""

_SOLID_VS = """
uniform mat4 u_view_proj;
uniform float u_floor_z;
in vec3 in_pos;
in vec3 in_norm;
in vec3 in_col;
in vec3 i_pos;
in vec3 i_c0;
in vec3 i_c1;
in vec3 i_c2;
in vec3 i_scale;
in vec4 i_color;
out vec3 v_world;
out vec3 v_norm;
out vec4 v_color;
void main() {
    mat3 R = mat3(i_c0, i_c1, i_c2);
    vec3 w = i_pos + R * (in_pos * i_scale);
    // Normals of a non-uniformly scaled solid: inverse-transpose of R*S is R*S^-1.
    v_norm = R * (in_norm / i_scale);
#ifdef SHADOW
    vec3 L = normalize(u_key_dir);
    w = w - L * ((w.z - u_floor_z) / L.z);
    w.z = u_floor_z + 0.001;
#endif
    v_world = w;
    v_color = vec4(in_col, 1.0) * i_color;
#ifdef VLIT
    // The moving solids are lit per vertex: their meshes are fine enough (24 segments)
    // that it looks the same, and their pixels then cost a copy of the colour.
    v_color.rgb = shade(v_color.rgb, normalize(v_norm), w);
#endif
    gl_Position = u_view_proj * vec4(w, 1.0);
}
"""

_SOLID_FS = """
uniform vec3 u_background;
uniform vec3 u_floor_color;
uniform vec3 u_grid_color;
uniform vec3 u_floor_light;
uniform float u_shadow_alpha;
uniform float u_grid;
uniform float u_floor_half;
in vec3 v_world;
in vec3 v_norm;
in vec4 v_color;
out vec4 f_color;
void main() {
#if defined(FLAT) || defined(VLIT)
    f_color = v_color;
#elif defined(FLOOR) || defined(SHADOW)
    // Floor and the shadows on it share one colour: a shadow is the floor darkened, drawn
    // opaque, so overlapping shadows never darken twice.  The floor is flat and matte, so
    // its lighting (u_floor_light) is one constant computed on the CPU.
    vec2 g = abs(fract(v_world.xy / u_grid + 0.5) - 0.5) * u_grid;
    float line = 1.0 - smoothstep(0.004, 0.008, min(g.x, g.y));
    vec3 c = mix(u_floor_color, u_grid_color, line) * u_floor_light;
#ifdef SHADOW
    c *= 1.0 - u_shadow_alpha;
#endif
    // The floor fades into the background toward its edges: no visible horizon line.
    float r = length(v_world.xy) / u_floor_half;
    f_color = vec4(mix(c, u_background, smoothstep(0.35, 1.0, r)), 1.0);
#else
    f_color = vec4(shade(v_color.rgb, normalize(v_norm), v_world), v_color.a);
#endif
}
"""

# One program per pass, specialised at compile time: an "uber-shader" branching on a
# uniform costs several times more per pixel on Mesa's llvmpipe.
SOLID_MODES: tuple[str, ...] = ("LIT", "VLIT", "SHADOW", "FLAT", "FLOOR")


def solid_sources(mode: str) -> tuple[str, str]:
    """(vertex, fragment) sources of the SOLID program for one pass."""
    if mode not in SOLID_MODES:
        raise ValueError(mode)
    head = f"#version 330\n#define {mode}\n"
    return head + _LIGHTING + _SOLID_VS, head + _LIGHTING + _SOLID_FS


TRAIL_VS = """
#version 330
uniform mat4 u_view_proj;
uniform vec2 u_viewport;
uniform float u_width_px;
in vec3 in_pos;
in vec3 in_next;
in float in_side;
in vec4 in_color;
out vec4 v_color;
void main() {
    vec4 a = u_view_proj * vec4(in_pos, 1.0);
    vec4 b = u_view_proj * vec4(in_next, 1.0);
    vec2 sa = a.xy / a.w * u_viewport;
    vec2 sb = b.xy / b.w * u_viewport;
    vec2 d = sb - sa;
    float len = length(d);
    d = len > 1e-6 ? d / len : vec2(1.0, 0.0);
    vec2 n = vec2(-d.y, d.x) * in_side * u_width_px;  // pixels (viewport is half-size)
    a.xy += n / u_viewport * a.w * 0.5;
    v_color = in_color;
    gl_Position = a;
}
"""

TRAIL_FS = """
#version 330
in vec4 v_color;
out vec4 f_color;
void main() { f_color = v_color; }
"""

OVERLAY_VS = """
#version 330
uniform vec4 u_rect;   // x0, y0, x1, y1 in NDC
in vec2 in_uv;
out vec2 v_uv;
void main() {
    v_uv = in_uv;
    gl_Position = vec4(mix(u_rect.xy, u_rect.zw, in_uv), 0.0, 1.0);
}
"""

OVERLAY_FS = """
#version 330
uniform sampler2D u_tex;
in vec2 v_uv;
out vec4 f_color;
void main() { f_color = texture(u_tex, v_uv); }
"""


# BT.709 luma weights and the limited ("TV") range of 8-bit Y'CbCr (ITU-R BT.709-6,
# items 3.2-3.5; 16-235 for Y', 16-240 for Cb and Cr): what the encoder is told it gets.
BT709_KR, BT709_KB = 0.2126, 0.0722

_YCBCR = f"""
void percscore_ycbcr(vec4 c) {{
    // The colour the RGB framebuffer would hold (each channel clamped to [0, 1]) as BT.709
    // limited-range Y'CbCr: Y' into the luma target, Cb and Cr into the chroma target
    // (FFmpeg's nv24 layout once read back); alpha rides along for blending.
    vec3 rgb = clamp(c.rgb, 0.0, 1.0);
    float y = dot(rgb, vec3({BT709_KR}, {1.0 - BT709_KR - BT709_KB}, {BT709_KB}));
    float cb = (rgb.b - y) / {2.0 * (1.0 - BT709_KB)};
    float cr = (rgb.r - y) / {2.0 * (1.0 - BT709_KR)};
    f_luma = vec4((16.0 + 219.0 * y) / 255.0, 0.0, 0.0, c.a);
    f_chroma = vec4((128.0 + 224.0 * cb) / 255.0, (128.0 + 224.0 * cr) / 255.0, 0.0, c.a);
}}
"""


def ycbcr_fragment(source: str) -> str:
    """A fragment shader (one that writes ``out vec4 f_color`` in ``main``) turned into one
    that writes the same colour as BT.709 Y'CbCr into two targets: Y' (location 0, one
    channel) and Cb, Cr (location 1, two channels).

    Blending stays right: Y'CbCr is an affine function of R'G'B' and alpha blending an
    affine combination, so blending the converted colours gives the conversion of the
    blended colour (up to the framebuffer's 8-bit rounding, now done in Y'CbCr)."""
    if source.count("out vec4 f_color;") != 1 or source.count("void main()") != 1:
        raise ValueError("expected one 'out vec4 f_color;' and one 'void main()'")
    body = source.replace("out vec4 f_color;", "vec4 f_color;\nlayout(location = 0) out vec4 f_luma;\n"
                          "layout(location = 1) out vec4 f_chroma;").replace("void main()", "void percscore_shade()")
    return body + _YCBCR + "void main() {\n    percscore_shade();\n    percscore_ycbcr(f_color);\n}\n"


def ycbcr_color(rgb) -> tuple[float, float, float]:
    """The (Y', Cb, Cr) values in [0, 1] of an R'G'B' colour, as :func:`ycbcr_fragment`
    writes them (e.g. the clear colour)."""
    r, g, b = (min(1.0, max(0.0, float(x))) for x in rgb)
    y = BT709_KR * r + (1.0 - BT709_KR - BT709_KB) * g + BT709_KB * b
    cb, cr = (b - y) / (2.0 * (1.0 - BT709_KB)), (r - y) / (2.0 * (1.0 - BT709_KR))
    return (16.0 + 219.0 * y) / 255.0, (128.0 + 224.0 * cb) / 255.0, (128.0 + 224.0 * cr) / 255.0
