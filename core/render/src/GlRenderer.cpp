// The OpenGL back end: an EGL context with no window (Mesa's surfaceless platform, or the
// default display), a framebuffer object of the camera's size, one shader pair that does what
// the CPU rasterizer does: OpenCV-convention projection, Gouraud Lambert shading, bilinear
// texture lookup, depth test on 1/z ordering, alpha blending.

#define GL_GLEXT_PROTOTYPES 1
#define EGL_EGLEXT_PROTOTYPES 1
#include <map>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <glm/gtc/type_ptr.hpp>

#include "RendererBackends.h"
#include "thead/base/Error.h"

namespace thead::core::detail {
namespace {

const char* kVertex = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec2 texcoord;
layout(location = 2) in vec3 normal;
uniform mat4 modelToCamera;
uniform mat3 normalToCamera;
uniform vec4 intrinsics;  // fx, fy, cx + 0.5, cy + 0.5
uniform vec2 size;
uniform vec3 toLight;
uniform vec2 lighting;    // ambient, diffuse
uniform bool lit;
out vec2 uv;
out float shade;
void main() {
  vec4 p = modelToCamera * vec4(position, 1.0);
  const float n = 1.0, f = 100000.0;
  gl_Position = vec4((intrinsics.x * p.x + intrinsics.z * p.z) * 2.0 / size.x - p.z,
                     (intrinsics.y * p.y + intrinsics.w * p.z) * 2.0 / size.y - p.z,
                     ((f + n) * p.z - 2.0 * f * n) / (f - n), p.z);
  uv = vec2(texcoord.x, 1.0 - texcoord.y);
  shade = lit ? lighting.x + lighting.y * max(0.0, dot(normalize(normalToCamera * normal), toLight)) : 1.0;
}
)";

const char* kFragment = R"(#version 330 core
in vec2 uv;
in float shade;
uniform sampler2D tex;
uniform bool blend;
out vec4 colour;
void main() {
  vec4 t = texture(tex, uv);
  if (blend && t.a <= 0.0) discard;
  colour = vec4(min(vec3(1.0), t.rgb * shade), blend ? t.a : 1.0);
}
)";

class GlRenderer final : public Renderer {
 public:
  GlRenderer(const CameraIntrinsics& c, EGLDisplay dpy, EGLContext ctx) : Renderer(c), dpy_(dpy), ctx_(ctx) {}
  ~GlRenderer() override {
    if (current()) {
      glDeleteFramebuffers(1, &fbo_);
      glDeleteRenderbuffers(2, rb_);
      glDeleteTextures(1, &tex_);
      for (auto& [key, name] : cached_) glDeleteTextures(1, &name);
      glDeleteBuffers(4, vbo_);
      glDeleteVertexArrays(1, &vao_);
      glDeleteProgram(program_);
    }
    eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(dpy_, ctx_);
  }

  bool setUp(std::string* why) {
    if (!current()) return fail(why, "eglMakeCurrent failed");
    const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    description_ = std::string("opengl: ") + (renderer ? renderer : "?");
    program_ = glCreateProgram();
    for (auto [type, src] : {std::pair{GL_VERTEX_SHADER, kVertex}, std::pair{GL_FRAGMENT_SHADER, kFragment}}) {
      GLuint s = glCreateShader(type);
      glShaderSource(s, 1, &src, nullptr);
      glCompileShader(s);
      GLint ok = 0;
      glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
      if (!ok) {
        char log[1024];
        glGetShaderInfoLog(s, sizeof log, nullptr, log);
        return fail(why, std::string("shader: ") + log);
      }
      glAttachShader(program_, s);
      glDeleteShader(s);
    }
    glLinkProgram(program_);
    GLint ok = 0;
    glGetProgramiv(program_, GL_LINK_STATUS, &ok);
    if (!ok) return fail(why, "shader program did not link");
    glGenFramebuffers(1, &fbo_);
    glGenRenderbuffers(2, rb_);
    glBindRenderbuffer(GL_RENDERBUFFER, rb_[0]);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, camera_.width, camera_.height);
    glBindRenderbuffer(GL_RENDERBUFFER, rb_[1]);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, camera_.width, camera_.height);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_[0]);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_[1]);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) return fail(why, "framebuffer incomplete");
    glGenTextures(1, &tex_);
    glGenBuffers(4, vbo_);
    glGenVertexArrays(1, &vao_);
    return glGetError() == GL_NO_ERROR || fail(why, "OpenGL error during set-up");
  }

  RendererKind kind() const override { return RendererKind::OpenGl; }
  std::string description() const override { return description_; }

  void begin(const cv::Scalar& bg) override {
    current();
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glViewport(0, 0, camera_.width, camera_.height);
    glClearColor(static_cast<float>(bg[0] / 255), static_cast<float>(bg[1] / 255), static_cast<float>(bg[2] / 255),
                 1.0f);
    glClearDepth(1.0);
    glDepthMask(GL_TRUE);  // glClear honours the depth write mask a draw without depth writes left off
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  }

  void draw(const DrawCall& call) override {
    THEAD_ASSERT(call.mesh && call.texture && !call.texture->empty(), "a draw call needs a mesh and a texture");
    current();
    const RenderMesh& m = *call.mesh;
    const cv::Mat& t = *call.texture;
    const int ch = t.channels();
    glActiveTexture(GL_TEXTURE0);
    GLuint name = tex_;
    bool uploadTexture = true;
    if (call.textureKey) {
      auto it = cached_.find(call.textureKey);
      if (it != cached_.end()) {
        name = it->second;
        uploadTexture = false;
      } else {
        glGenTextures(1, &name);
        cached_[call.textureKey] = name;
      }
    }
    glBindTexture(GL_TEXTURE_2D, name);
    if (uploadTexture) {
      glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
      cv::Mat cont = t.isContinuous() ? t : t.clone();
      // BGR data stored as RGB: the channels come back in the same order on read-back.
      glTexImage2D(GL_TEXTURE_2D, 0, ch == 4 ? GL_RGBA8 : GL_RGB8, t.cols, t.rows, 0, ch == 4 ? GL_RGBA : GL_RGB,
                   GL_UNSIGNED_BYTE, cont.data);
    }
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);

    glBindVertexArray(vao_);
    auto upload = [&](int slot, const void* data, size_t bytes, int comps) {
      glBindBuffer(GL_ARRAY_BUFFER, vbo_[slot]);
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(bytes), data, GL_STREAM_DRAW);
      glVertexAttribPointer(slot, comps, GL_FLOAT, GL_FALSE, 0, nullptr);
      glEnableVertexAttribArray(slot);
    };
    upload(0, m.positions.data(), m.positions.size() * sizeof(glm::vec3), 3);
    upload(1, m.texcoords.data(), m.texcoords.size() * sizeof(glm::vec2), 2);
    const bool lit = !m.normals.empty();
    if (lit)
      upload(2, m.normals.data(), m.normals.size() * sizeof(glm::vec3), 3);
    else
      glDisableVertexAttribArray(2);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, vbo_[3]);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(m.triangles.size() * sizeof(glm::uvec3)),
                 m.triangles.data(), GL_STREAM_DRAW);

    glUseProgram(program_);
    glm::mat4 mc(call.modelToCamera);
    glm::mat3 nc(glm::dmat3(call.modelToCamera));
    glUniformMatrix4fv(glGetUniformLocation(program_, "modelToCamera"), 1, GL_FALSE, glm::value_ptr(mc));
    glUniformMatrix3fv(glGetUniformLocation(program_, "normalToCamera"), 1, GL_FALSE, glm::value_ptr(nc));
    glUniform4f(glGetUniformLocation(program_, "intrinsics"), static_cast<float>(camera_.fx),
                static_cast<float>(camera_.fy), static_cast<float>(camera_.cx + 0.5),
                static_cast<float>(camera_.cy + 0.5));
    glUniform2f(glGetUniformLocation(program_, "size"), static_cast<float>(camera_.width),
                static_cast<float>(camera_.height));
    glm::vec3 l = glm::normalize(call.toLight);
    glUniform3f(glGetUniformLocation(program_, "toLight"), l.x, l.y, l.z);
    glUniform2f(glGetUniformLocation(program_, "lighting"), call.ambient, call.diffuse);
    glUniform1i(glGetUniformLocation(program_, "lit"), lit);
    const bool blend = call.blend && ch == 4;
    glUniform1i(glGetUniformLocation(program_, "blend"), blend);
    glUniform1i(glGetUniformLocation(program_, "tex"), 0);

    if (call.depthTest)
      glEnable(GL_DEPTH_TEST), glDepthFunc(GL_LESS);
    else
      glDisable(GL_DEPTH_TEST);
    glDepthMask(call.depthWrite ? GL_TRUE : GL_FALSE);
    if (blend)
      glEnable(GL_BLEND), glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    else
      glDisable(GL_BLEND);
    // Front faces are clockwise in image coordinates (y down), the same in GL window coordinates.
    glFrontFace(GL_CW);
    if (call.cullBackFaces)
      glEnable(GL_CULL_FACE), glCullFace(GL_BACK);
    else
      glDisable(GL_CULL_FACE);
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(m.triangles.size() * 3), GL_UNSIGNED_INT, nullptr);
  }

  cv::Mat finish() override {
    current();
    cv::Mat out(camera_.height, camera_.width, CV_8UC3);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    // GL's row 0 is image row 0 (the projection maps image y to GL y directly).
    glReadPixels(0, 0, camera_.width, camera_.height, GL_RGB, GL_UNSIGNED_BYTE, out.data);
    return out;
  }

 private:
  bool current() { return eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_) == EGL_TRUE; }
  static bool fail(std::string* why, std::string m) {
    if (why) *why = std::move(m);
    return false;
  }

  EGLDisplay dpy_;
  EGLContext ctx_;
  std::string description_;
  std::map<uint64_t, GLuint> cached_;  // textures kept by key
  GLuint program_ = 0, fbo_ = 0, rb_[2] = {0, 0}, tex_ = 0, vbo_[4] = {0, 0, 0, 0}, vao_ = 0;
};

EGLDisplay display(std::string* why) {
  static EGLDisplay dpy = [] {
    auto getPlatformDisplay =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    EGLDisplay d = EGL_NO_DISPLAY;
    if (getPlatformDisplay) d = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    if (d != EGL_NO_DISPLAY && eglInitialize(d, &major, &minor)) return d;
    d = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    if (d != EGL_NO_DISPLAY && eglInitialize(d, &major, &minor)) return d;
    return EGL_NO_DISPLAY;
  }();
  if (dpy == EGL_NO_DISPLAY && why) *why = "no EGL display (surfaceless or default)";
  return dpy;
}

}  // namespace

std::unique_ptr<Renderer> makeGlRenderer(const CameraIntrinsics& camera, std::string* why) {
  if (const char* off = std::getenv("THEAD_NO_OPENGL"); off && *off && std::string(off) != "0") {
    if (why) *why = "disabled by THEAD_NO_OPENGL";
    return nullptr;
  }
  EGLDisplay dpy = display(why);
  if (dpy == EGL_NO_DISPLAY) return nullptr;
  if (!eglBindAPI(EGL_OPENGL_API)) {
    if (why) *why = "EGL has no desktop OpenGL";
    return nullptr;
  }
  const EGLint cfgAttr[] = {EGL_SURFACE_TYPE, 0, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                            EGL_NONE};  // no window: any surface type
  EGLConfig cfg;
  EGLint n = 0;
  if (!eglChooseConfig(dpy, cfgAttr, &cfg, 1, &n) || n < 1) {
    if (why) *why = "no EGL config for OpenGL";
    return nullptr;
  }
  const EGLint ctxAttr[] = {
      EGL_CONTEXT_MAJOR_VERSION,           3,       EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
      EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  EGLContext ctx = eglCreateContext(dpy, cfg, EGL_NO_CONTEXT, ctxAttr);
  if (ctx == EGL_NO_CONTEXT) {
    if (why) *why = "no OpenGL 3.3 core context";
    return nullptr;
  }
  auto r = std::make_unique<GlRenderer>(camera, dpy, ctx);
  if (!r->setUp(why)) return nullptr;
  return r;
}

}  // namespace thead::core::detail
