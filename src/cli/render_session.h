// What makes the images of `fvr render`, the same to the command in one process and under
// mpiexec: a session prepared from the source and the options, which renders a list of views
// and hands their images, in order, to the process that writes them.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fvr/ctf.h"
#include "fvr/image.h"
#include "fvr/io/source.h"
#include "fvr/renderer.h"
#include "fvr/view.h"
#include "progress.h"

namespace fvr::cli {

using ImagesSink = std::function<void(std::size_t index, std::vector<Image>&& channels)>;

class RenderSession {
 public:
  virtual ~RenderSession() = default;

  // Whether this process writes the outputs and the summary (under mpiexec, rank 0 only).
  virtual bool writes() const = 0;
  // The grid the views are resolved against.
  virtual const VolumeGeometry& grid() const = 0;
  // Runs `f` where every process takes part: under mpiexec an error on any rank is every
  // rank's, so that none is left waiting.
  virtual void together(const std::function<void()>& f) const = 0;
  // The views' images, handed to `sink` on the writing process in order; with `ctfs` (one per
  // view), each view's image through its own CTF.
  virtual void render(const std::vector<View>& views, const ImagesSink& sink, RenderReport& report,
                      const std::vector<Ctf>& ctfs = {}) = 0;
  // The summary's "what": the source and how it was rendered ("blobs phantom 64^3
  // (kaiser-bessel w=5 ..., depth cue 0.5)"), after render().
  virtual std::string what(const std::vector<View>& views) const = 0;
  virtual bool colour() const { return false; }
  // Seconds from the start to the prepared spectrum.
  double prepared_s() const { return prepared_s_; }

 protected:
  double prepared_s_ = 0;
};

// One process: the source loaded, a Renderer (a spectrum per channel) built.
std::unique_ptr<RenderSession> local_session(const io::SourceOptions& source, RenderOptions options,
                                             Progress& progress);

// Under mpiexec: the volume split into slabs over the ranks, the distributed spectrum built,
// every view rendered by all ranks (distributed_render.cpp). `reduction`: the views'
// reductions, blocking, pipelined or auto. Collective.
std::unique_ptr<RenderSession> distributed_session(const io::SourceOptions& source,
                                                   const RenderOptions& options,
                                                   const std::string& reduction,
                                                   Progress& progress);

}  // namespace fvr::cli
