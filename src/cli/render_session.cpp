#include "render_session.h"

#include <optional>
#include <string>
#include <utility>

#include "commands.h"

namespace fvr::cli {

namespace {

class LocalSession : public RenderSession {
 public:
  LocalSession(const io::SourceOptions& source_options, RenderOptions options, Progress& progress) {
    io::Source source = load_source(source_options, progress);
    description_ = source.description;
    colour_name_ = source.colour;
    colour_ = source.channels.size() == 3;
    // One spectrum per channel, each channel volume freed once its spectrum holds it
    options.spectrum.progress = [&progress](const std::string& stage, double f) {
      progress.update(stage, f);
    };
    lighting_ = options.project.lighting;
    renderer_.emplace(std::move(source.channels), options);
    prepared_s_ = progress.seconds();
  }

  bool writes() const override { return true; }
  const VolumeGeometry& grid() const override { return renderer_->geometry(); }
  void together(const std::function<void()>& f) const override { f(); }
  void render(const std::vector<View>& views, const ImagesSink& sink, RenderReport& report,
              const std::vector<Ctf>& ctfs) override {
    if (ctfs.empty()) return renderer_->render(views, sink, &report);
    ProjectOptions project = renderer_->options().project;
    for (std::size_t i = 0; i < views.size(); ++i) {
      project.ctf = ctfs[i];
      sink(i, renderer_->render(views[i], project, &report));
    }
  }
  std::string what(const std::vector<View>&) const override {
    const std::string method =
        (colour_ ? (renderer_->spectrum() ? renderer_->describe() + ", 3 spectra"
                                          : "raysum per channel")
                 : renderer_->describe()) +
        (lighting_.active() ? ", " + lighting_.describe() : "");
    return colour_ ? description_ + " (" + colour_name_ + "; " + method + ")"
                   : description_ + " (" + method + ")";
  }
  bool colour() const override { return colour_; }

 private:
  std::optional<Renderer> renderer_;
  std::string description_, colour_name_;
  bool colour_ = false;
  Lighting lighting_;
};

}  // namespace

std::unique_ptr<RenderSession> local_session(const io::SourceOptions& source, RenderOptions options,
                                             Progress& progress) {
  return std::make_unique<LocalSession>(source, std::move(options), progress);
}

}  // namespace fvr::cli
