#pragma once

#include <Eigen/Core>
#include <QOpenGLExtraFunctions>
#include <QString>
#include <memory>
#include <unordered_map>
#include <vector>

#include "widgets/view/geometry.hpp"

class QOpenGLShaderProgram;

namespace cubeplan::widgets {

/// How a mesh is shaded: Lit (Phong, headlight + key light), Glass (lit, translucent,
/// more opaque at grazing angles), Plume (unlit, fading along the unit cone's axis) or
/// Unlit (flat colour).
enum class Shading { Lit = 0, Glass = 1, Plume = 2, Unlit = 3 };

struct MeshDraw {
  std::shared_ptr<const MeshData> mesh;
  Eigen::Matrix4f model = Eigen::Matrix4f::Identity();
  Eigen::Vector4f colour = Eigen::Vector4f::Ones();  ///< RGBA in [0, 1]
  Shading shading = Shading::Lit;
  bool cullBackFaces = false;
};

/// One frame of the scene view, built on the CPU and drawn by SceneRenderer.
struct DrawList {
  Eigen::Matrix4f view = Eigen::Matrix4f::Identity();
  Eigen::Matrix4f projection = Eigen::Matrix4f::Identity();
  Eigen::Vector3f eye = Eigen::Vector3f::Zero();
  Eigen::Vector3f keyLight = Eigen::Vector3f::UnitZ();  ///< unit, towards the light
  Eigen::Vector4f backgroundTop = Eigen::Vector4f::Zero();
  Eigen::Vector4f backgroundBottom = Eigen::Vector4f::Zero();
  std::vector<MeshDraw> opaque;
  /// Depth-tested lines that write depth (the planned path) and those that do not
  /// (grid, CE samples), drawn in this order after the opaque meshes.
  std::vector<std::shared_ptr<const LineData>> opaqueLines;
  std::vector<std::shared_ptr<const LineData>> translucentLines;
  std::vector<MeshDraw> translucent;  ///< sorted back to front by the renderer
  std::vector<MeshDraw> onTop;        ///< drawn last over everything (the 3-D handle)
};

/// The OpenGL 3.3 core renderer of the scene view. One per GL context; construct,
/// initialize, render and destroy it with that context current. Geometry is uploaded
/// once per MeshData / LineData object (keyed by its address, dropped when the object is
/// freed), so a batch of CE samples is one vertex buffer and one draw call.
class SceneRenderer : protected QOpenGLExtraFunctions {
 public:
  SceneRenderer();
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  /// Compiles the shaders; false (with a message) when the context cannot run them.
  bool initialize(QString* error);
  /// Draws into the bound framebuffer of pixelWidth × pixelHeight pixels; line widths
  /// (given in logical pixels) are multiplied by pixelRatio.
  void render(const DrawList& frame, int pixelWidth, int pixelHeight, float pixelRatio);

 private:
  struct Buffer {
    unsigned vao = 0;
    unsigned vbo = 0;
    int vertexCount = 0;
    std::weak_ptr<const void> source;
  };
  const Buffer& meshBuffer(const std::shared_ptr<const MeshData>& mesh);
  const Buffer& lineBuffer(const std::shared_ptr<const LineData>& lines);
  void dropExpired();
  void drawMeshes(const std::vector<MeshDraw>& draws, const Eigen::Matrix4f& viewProjection,
                  const Eigen::Vector3f& eye, const Eigen::Vector3f& keyLight);
  void drawLines(const std::vector<std::shared_ptr<const LineData>>& lines,
                 const Eigen::Matrix4f& viewProjection, int width, int height, float ratio);

  bool initialized_ = false;
  std::unique_ptr<QOpenGLShaderProgram> meshProgram_;
  std::unique_ptr<QOpenGLShaderProgram> lineProgram_;
  std::unique_ptr<QOpenGLShaderProgram> backgroundProgram_;
  unsigned emptyVao_ = 0;
  std::unordered_map<const void*, Buffer> buffers_;
};

}  // namespace cubeplan::widgets
