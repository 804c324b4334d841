#include "widgets/view/scene_renderer.hpp"

#include <QOpenGLContext>
#include <QOpenGLShaderProgram>
#include <algorithm>

namespace cubeplan::widgets {

namespace {

const char* const kMeshVertex = R"(#version 330 core
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;
uniform mat4 uModel;
uniform mat4 uViewProjection;
uniform mat3 uNormalMatrix;
out vec3 vWorld;
out vec3 vNormal;
out float vAxial;
void main() {
  vec4 w = uModel * vec4(aPosition, 1.0);
  vWorld = w.xyz;
  vNormal = uNormalMatrix * aNormal;
  vAxial = aPosition.z;
  gl_Position = uViewProjection * w;
}
)";

const char* const kMeshFragment = R"(#version 330 core
in vec3 vWorld;
in vec3 vNormal;
in float vAxial;
uniform vec4 uColour;
uniform int uShading;  // 0 lit, 1 glass, 2 plume, 3 unlit
uniform vec3 uEye;
uniform vec3 uKeyLight;
out vec4 fragColour;
void main() {
  if (uShading == 2) {
    float s = clamp(vAxial, 0.0, 1.0);
    vec3 c = mix(vec3(1.0, 0.97, 0.86), uColour.rgb, smoothstep(0.0, 0.45, s));
    fragColour = vec4(c, uColour.a * (1.0 - s) * (1.0 - 0.5 * s));
    return;
  }
  if (uShading == 3) {
    fragColour = uColour;
    return;
  }
  vec3 n = normalize(vNormal);
  vec3 v = normalize(uEye - vWorld);
  if (!gl_FrontFacing) n = -n;
  float head = max(dot(n, v), 0.0);
  float key = max(dot(n, uKeyLight), 0.0);
  vec3 h = normalize(uKeyLight + v);
  float spec = 0.16 * pow(max(dot(n, h), 0.0), 40.0);
  vec3 c = uColour.rgb * (0.22 + 0.52 * head + 0.40 * key) + vec3(spec);
  float a = uColour.a;
  if (uShading == 1) {
    float rim = 1.0 - head;
    a = clamp(a * (1.0 + 2.2 * rim * rim), 0.0, 1.0);
  }
  fragColour = vec4(min(c, vec3(1.0)), a);
}
)";

const char* const kLineVertex = R"(#version 330 core
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec4 aColour;
layout(location = 2) in float aWidth;
uniform mat4 uViewProjection;
out vec4 vColour;
out float vWidth;
void main() {
  gl_Position = uViewProjection * vec4(aPosition, 1.0);
  vColour = aColour;
  vWidth = aWidth;
}
)";

// Expands each segment into a screen-aligned quad of the requested pixel width (core
// profiles have no wide lines), clipping at the near plane first.
const char* const kLineGeometry = R"(#version 330 core
layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;
in vec4 vColour[];
in float vWidth[];
uniform vec2 uViewport;
uniform float uPixelRatio;
out vec4 gColour;
void main() {
  vec4 c0 = gl_in[0].gl_Position;
  vec4 c1 = gl_in[1].gl_Position;
  vec4 k0 = vColour[0];
  vec4 k1 = vColour[1];
  const float eps = 1e-6;
  if (c0.w < eps && c1.w < eps) return;
  if (c0.w < eps) { float t = (eps - c0.w) / (c1.w - c0.w); c0 = mix(c0, c1, t); k0 = mix(k0, k1, t); }
  if (c1.w < eps) { float t = (eps - c1.w) / (c0.w - c1.w); c1 = mix(c1, c0, t); k1 = mix(k1, k0, t); }
  vec2 hv = 0.5 * uViewport;
  vec2 s0 = c0.xy / c0.w * hv;
  vec2 s1 = c1.xy / c1.w * hv;
  vec2 d = s1 - s0;
  float len = length(d);
  vec2 dir = len > 1e-6 ? d / len : vec2(1.0, 0.0);
  vec2 nrm = vec2(-dir.y, dir.x);
  float hw = 0.5 * max(vWidth[0] * uPixelRatio, 1.0);
  vec2 off = nrm * hw;
  vec2 ext = dir * hw * 0.5;
  vec2 q[4] = vec2[4](s0 - ext + off, s0 - ext - off, s1 + ext + off, s1 + ext - off);
  for (int i = 0; i < 4; ++i) {
    vec4 c = i < 2 ? c0 : c1;
    gl_Position = vec4(q[i] / hv * c.w, c.z, c.w);
    gColour = i < 2 ? k0 : k1;
    EmitVertex();
  }
  EndPrimitive();
}
)";

const char* const kLineFragment = R"(#version 330 core
in vec4 gColour;
out vec4 fragColour;
void main() { fragColour = gColour; }
)";

const char* const kBackgroundVertex = R"(#version 330 core
out vec2 vUv;
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  vUv = p;
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)";

const char* const kBackgroundFragment = R"(#version 330 core
in vec2 vUv;
uniform vec4 uTop;
uniform vec4 uBottom;
out vec4 fragColour;
void main() {
  vec3 c = mix(uBottom.rgb, uTop.rgb, clamp(vUv.y, 0.0, 1.0));
  vec2 d = vUv - vec2(0.5);
  c *= 1.0 - 0.28 * dot(d, d);
  fragColour = vec4(c, 1.0);
}
)";

std::unique_ptr<QOpenGLShaderProgram> compile(const char* vertex, const char* geometry,
                                              const char* fragment, QString* error) {
  auto p = std::make_unique<QOpenGLShaderProgram>();
  bool ok = p->addShaderFromSourceCode(QOpenGLShader::Vertex, vertex);
  if (ok && geometry) {
    ok = p->addShaderFromSourceCode(QOpenGLShader::Geometry, geometry);
  }
  ok = ok && p->addShaderFromSourceCode(QOpenGLShader::Fragment, fragment);
  ok = ok && p->link();
  if (!ok) {
    if (error) {
      *error = p->log();
    }
    return nullptr;
  }
  return p;
}

QMatrix4x4 toQt(const Eigen::Matrix4f& m) {
  return QMatrix4x4(m(0, 0), m(0, 1), m(0, 2), m(0, 3), m(1, 0), m(1, 1), m(1, 2), m(1, 3), m(2, 0),
                    m(2, 1), m(2, 2), m(2, 3), m(3, 0), m(3, 1), m(3, 2), m(3, 3));
}

QMatrix3x3 toQt(const Eigen::Matrix3f& m) {
  const float v[9] = {m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1),
                      m(1, 2), m(2, 0), m(2, 1), m(2, 2)};
  return QMatrix3x3(v);
}

}  // namespace

SceneRenderer::SceneRenderer() = default;

SceneRenderer::~SceneRenderer() {
  if (!initialized_ || !QOpenGLContext::currentContext()) {
    return;
  }
  for (auto& [key, b] : buffers_) {
    glDeleteBuffers(1, &b.vbo);
    glDeleteVertexArrays(1, &b.vao);
  }
  glDeleteVertexArrays(1, &emptyVao_);
}

bool SceneRenderer::initialize(QString* error) {
  QOpenGLContext* context = QOpenGLContext::currentContext();
  if (!context) {
    if (error) {
      *error = QStringLiteral("no current OpenGL context");
    }
    return false;
  }
  const QSurfaceFormat f = context->format();
  if (context->isOpenGLES() || f.version() < qMakePair(3, 3)) {
    if (error) {
      *error =
          QStringLiteral("OpenGL 3.3 is required; this context provides %1 %2.%3")
              .arg(context->isOpenGLES() ? QStringLiteral("OpenGL ES") : QStringLiteral("OpenGL"))
              .arg(f.majorVersion())
              .arg(f.minorVersion());
    }
    return false;
  }
  initializeOpenGLFunctions();
  QString log;
  meshProgram_ = compile(kMeshVertex, nullptr, kMeshFragment, &log);
  if (meshProgram_) {
    lineProgram_ = compile(kLineVertex, kLineGeometry, kLineFragment, &log);
  }
  if (lineProgram_) {
    backgroundProgram_ = compile(kBackgroundVertex, nullptr, kBackgroundFragment, &log);
  }
  if (!backgroundProgram_) {
    if (error) {
      *error = QStringLiteral("the scene shaders did not compile: ") + log;
    }
    meshProgram_.reset();
    lineProgram_.reset();
    return false;
  }
  glGenVertexArrays(1, &emptyVao_);
  initialized_ = true;
  return true;
}

const SceneRenderer::Buffer& SceneRenderer::meshBuffer(
    const std::shared_ptr<const MeshData>& mesh) {
  auto it = buffers_.find(mesh.get());
  if (it != buffers_.end() && !it->second.source.expired()) {
    return it->second;
  }
  Buffer b;
  if (it != buffers_.end()) {
    b = it->second;  // address reused after the old object was freed: refill its buffer
  } else {
    glGenVertexArrays(1, &b.vao);
    glGenBuffers(1, &b.vbo);
  }
  b.vertexCount = mesh->vertexCount();
  b.source = mesh;
  glBindVertexArray(b.vao);
  glBindBuffer(GL_ARRAY_BUFFER, b.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh->vertices.size() * sizeof(float)),
               mesh->vertices.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                        reinterpret_cast<const void*>(3 * sizeof(float)));
  glBindVertexArray(0);
  return buffers_[mesh.get()] = b;
}

const SceneRenderer::Buffer& SceneRenderer::lineBuffer(
    const std::shared_ptr<const LineData>& lines) {
  auto it = buffers_.find(lines.get());
  if (it != buffers_.end() && !it->second.source.expired()) {
    return it->second;
  }
  Buffer b;
  if (it != buffers_.end()) {
    b = it->second;
  } else {
    glGenVertexArrays(1, &b.vao);
    glGenBuffers(1, &b.vbo);
  }
  b.vertexCount = lines->vertexCount();
  b.source = lines;
  glBindVertexArray(b.vao);
  glBindBuffer(GL_ARRAY_BUFFER, b.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(lines->vertices.size() * sizeof(float)),
               lines->vertices.data(), GL_STATIC_DRAW);
  const GLsizei stride = 8 * sizeof(float);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, stride,
                        reinterpret_cast<const void*>(3 * sizeof(float)));
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 1, GL_FLOAT, GL_FALSE, stride,
                        reinterpret_cast<const void*>(7 * sizeof(float)));
  glBindVertexArray(0);
  return buffers_[lines.get()] = b;
}

void SceneRenderer::dropExpired() {
  for (auto it = buffers_.begin(); it != buffers_.end();) {
    if (it->second.source.expired()) {
      glDeleteBuffers(1, &it->second.vbo);
      glDeleteVertexArrays(1, &it->second.vao);
      it = buffers_.erase(it);
    } else {
      ++it;
    }
  }
}

void SceneRenderer::drawMeshes(const std::vector<MeshDraw>& draws,
                               const Eigen::Matrix4f& viewProjection, const Eigen::Vector3f& eye,
                               const Eigen::Vector3f& keyLight) {
  if (draws.empty()) {
    return;
  }
  meshProgram_->bind();
  meshProgram_->setUniformValue("uViewProjection", toQt(viewProjection));
  meshProgram_->setUniformValue("uEye", QVector3D(eye.x(), eye.y(), eye.z()));
  meshProgram_->setUniformValue("uKeyLight", QVector3D(keyLight.x(), keyLight.y(), keyLight.z()));
  for (const MeshDraw& d : draws) {
    if (!d.mesh || d.mesh->vertexCount() == 0) {
      continue;
    }
    const Buffer& b = meshBuffer(d.mesh);
    const Eigen::Matrix3f linear = d.model.topLeftCorner<3, 3>();
    const Eigen::Matrix3f normal = linear.inverse().transpose();
    meshProgram_->setUniformValue("uModel", toQt(d.model));
    meshProgram_->setUniformValue("uNormalMatrix", toQt(normal));
    meshProgram_->setUniformValue("uColour",
                                  QVector4D(d.colour[0], d.colour[1], d.colour[2], d.colour[3]));
    meshProgram_->setUniformValue("uShading", static_cast<int>(d.shading));
    if (d.cullBackFaces) {
      glEnable(GL_CULL_FACE);
    } else {
      glDisable(GL_CULL_FACE);
    }
    if (d.shading == Shading::Plume) {
      glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE, GL_ZERO, GL_ONE);
    } else {
      glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    }
    glBindVertexArray(b.vao);
    glDrawArrays(GL_TRIANGLES, 0, b.vertexCount);
  }
  glBindVertexArray(0);
  glDisable(GL_CULL_FACE);
  glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
}

void SceneRenderer::drawLines(const std::vector<std::shared_ptr<const LineData>>& lines,
                              const Eigen::Matrix4f& viewProjection, int width, int height,
                              float ratio) {
  if (lines.empty()) {
    return;
  }
  lineProgram_->bind();
  lineProgram_->setUniformValue("uViewProjection", toQt(viewProjection));
  lineProgram_->setUniformValue("uViewport",
                                QVector2D(static_cast<float>(width), static_cast<float>(height)));
  lineProgram_->setUniformValue("uPixelRatio", ratio);
  for (const auto& l : lines) {
    if (!l || l->vertexCount() == 0) {
      continue;
    }
    const Buffer& b = lineBuffer(l);
    glBindVertexArray(b.vao);
    glDrawArrays(GL_LINES, 0, b.vertexCount);
  }
  glBindVertexArray(0);
}

void SceneRenderer::render(const DrawList& frame, int pixelWidth, int pixelHeight,
                           float pixelRatio) {
  if (!initialized_) {
    return;
  }
  dropExpired();
  glViewport(0, 0, pixelWidth, pixelHeight);
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_STENCIL_TEST);
  glDisable(GL_CULL_FACE);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glDepthMask(GL_TRUE);
  glClearColor(0.0f, 0.0f, 0.0f, 1.0f);
  glClearDepthf(1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

  // Background gradient.
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  backgroundProgram_->bind();
  backgroundProgram_->setUniformValue(
      "uTop", QVector4D(frame.backgroundTop[0], frame.backgroundTop[1], frame.backgroundTop[2], 1));
  backgroundProgram_->setUniformValue(
      "uBottom", QVector4D(frame.backgroundBottom[0], frame.backgroundBottom[1],
                           frame.backgroundBottom[2], 1));
  glBindVertexArray(emptyVao_);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glBindVertexArray(0);

  const Eigen::Matrix4f vp = frame.projection * frame.view;
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glEnable(GL_BLEND);
  glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);

  drawMeshes(frame.opaque, vp, frame.eye, frame.keyLight);
  drawLines(frame.opaqueLines, vp, pixelWidth, pixelHeight, pixelRatio);

  glDepthMask(GL_FALSE);
  drawLines(frame.translucentLines, vp, pixelWidth, pixelHeight, pixelRatio);
  std::vector<MeshDraw> sorted = frame.translucent;
  std::stable_sort(sorted.begin(), sorted.end(), [&](const MeshDraw& a, const MeshDraw& b) {
    const Eigen::Vector3f pa = a.model.block<3, 1>(0, 3), pb = b.model.block<3, 1>(0, 3);
    return (pa - frame.eye).squaredNorm() > (pb - frame.eye).squaredNorm();
  });
  drawMeshes(sorted, vp, frame.eye, frame.keyLight);
  glDepthMask(GL_TRUE);

  if (!frame.onTop.empty()) {
    glClear(GL_DEPTH_BUFFER_BIT);
    drawMeshes(frame.onTop, vp, frame.eye, frame.keyLight);
  }
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glUseProgram(0);
}

}  // namespace cubeplan::widgets
