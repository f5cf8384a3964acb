// The Python module `rollerdem` (its compiled part, _rollerdem; apps/python/rollerdem/__init__.py wraps it and
// docs/python.md is its manual). It drives core::Simulation as the command line does, in steps: the step loop,
// series, checks and output are the same code. The GIL is released while the engine runs and taken only to call
// the user's callbacks between steps.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <toml.hpp>
#include <vector>

#include "backends/compat.hpp"
#include "core/measurements.hpp"
#include "core/recorder.hpp"
#include "core/scene.hpp"
#include "core/series.hpp"
#include "core/simulation.hpp"
#include "rollerdem_version.hpp"

namespace py = pybind11;

namespace {

// ---- Kokkos: initialised once per process on first use, finalised at interpreter exit ---------------------------
class PySimulation;

struct Runtime {
  bool up = false, down = false, owner = false;
  int threads = 0;  // the host space's concurrency once initialised
  std::set<PySimulation*> live;
};
Runtime& runtime() {
  static Runtime r;
  return r;
}

int host_concurrency() { return static_cast<int>(Kokkos::DefaultHostExecutionSpace().concurrency()); }

void shutdown();

void ensure_kokkos(std::optional<int> threads) {
  Runtime& r = runtime();
  if (r.down) throw std::runtime_error("rollerdem: Kokkos was finalised at interpreter exit; no simulation can start after it");
  if (threads && *threads < 1) throw std::invalid_argument(fmt::format("rollerdem: threads = {}: give 1 or more", *threads));
  if (r.up) {
    if (threads && *threads != r.threads)
      throw std::runtime_error(fmt::format("rollerdem: Kokkos is already initialised in this process with {} threads, and a process keeps "
                                           "its thread count: pass threads={} or leave threads out (asked for {})",
                                           r.threads, r.threads, *threads));
    return;
  }
  if (Kokkos::is_initialized()) {  // by another module of the process: use it, leave its finalisation to it
    r.owner = false;
  } else {
    rd::compat::initialize(threads.value_or(0));
    r.owner = true;
  }
  r.up = true;
  r.threads = host_concurrency();
  if (threads && *threads != r.threads)
    throw std::runtime_error(fmt::format("rollerdem: asked for {} threads, Kokkos runs {} (the host space's limit or OMP_NUM_THREADS)", *threads, r.threads));
  py::module_::import("atexit").attr("register")(py::cpp_function(&shutdown));
}

// A particle array's allocation held by a NumPy array; after finalisation it is left to the process's end.
void release_keep(void* p) {
  auto* keep = static_cast<std::shared_ptr<void>*>(p);
  if (!runtime().down) delete keep;
}

// ---- dicts mirroring the TOML --------------------------------------------------------------------------------
toml::value to_toml(const py::handle& o, const std::string& key) {
  if (py::isinstance<py::bool_>(o)) return toml::value(o.cast<bool>());
  if (py::isinstance<py::int_>(o)) return toml::value(o.cast<long long>());
  if (py::isinstance<py::float_>(o)) return toml::value(o.cast<double>());
  if (py::isinstance<py::str>(o)) return toml::value(o.cast<std::string>());
  if (py::isinstance<py::dict>(o)) {
    toml::table t;
    for (const auto& [k, v] : o.cast<py::dict>()) {
      if (!py::isinstance<py::str>(k)) throw rd::SceneError(fmt::format("scene dict: key {} in '{}' is not a string", py::repr(k).cast<std::string>(), key));
      const std::string name = k.cast<std::string>();
      t[name] = to_toml(v, key.empty() ? name : key + "." + name);
    }
    return toml::value(t);
  }
  if (py::isinstance<py::list>(o) || py::isinstance<py::tuple>(o)) {
    toml::array a;
    std::size_t i = 0;
    for (const auto& v : o) a.push_back(to_toml(v, fmt::format("{}[{}]", key, i++)));
    return toml::value(a);
  }
  // NumPy scalars and the like: as float or int when they convert exactly
  if (py::hasattr(o, "item")) return to_toml(o.attr("item")(), key);
  throw rd::SceneError(fmt::format("scene dict: '{}' = {} is not a TOML value (a bool, int, float, str, dict or list)", key,
                                   py::repr(o).cast<std::string>()));
}

std::string toml_text(const toml::value& v) {
  std::ostringstream o;
  o << toml::format(v);
  return o.str();
}

// A dict's scene, through the scene checker: its messages as for a file, less the line number (the dict has no
// lines; its TOML text is made here).
rd::Scene scene_from_dict(const py::handle& d, const std::string& path) {
  const std::string text = toml_text(to_toml(d, ""));
  try {
    return rd::parse_scene(text, path);
  } catch (const rd::SceneError& e) {
    std::string msg = e.what();
    const std::string head = path + ":";
    if (msg.rfind(head, 0) == 0) {
      std::size_t k = head.size();
      while (k < msg.size() && std::isdigit(static_cast<unsigned char>(msg[k]))) ++k;
      if (k > head.size() && k < msg.size() && msg[k] == ':') msg.erase(head.size() - 1, k - head.size() + 1);
    }
    throw rd::SceneError(msg);
  }
}

// ---- rows of the run's series as dicts -----------------------------------------------------------------------
template <class Fill> py::dict row_dict(Fill&& fill) {
  rd::Row names(true);
  fill(names);
  const std::vector<double> values = rd::row_values(fill);
  py::dict d;
  for (std::size_t k = 0; k < values.size(); ++k) d[py::str(names.columns()[k].name)] = values[k];
  return d;
}

template <class T> py::array_t<T> array_of(const std::vector<T>& v, long long rows, int cols) {
  if (cols <= 1) {
    py::array_t<T> a(rows);
    std::copy(v.begin(), v.begin() + rows, a.mutable_data());
    return a;
  }
  py::array_t<T> a({rows, static_cast<long long>(cols)});
  std::copy(v.begin(), v.begin() + rows * cols, a.mutable_data());
  return a;
}

py::dict summary_dict(const rd::RunSummary& s, int dim) {
  py::dict d;
  py::list readings;  // per pass, as /series/readings rows
  for (const rd::PassReadings& p : s.readings) readings.append(row_dict([&](rd::Row& r) { rd::series::readings(r, dim, p); }));
  d["readings"] = readings;
  py::dict regions;  // [[measure]] at the end, by /series/regions column
  for (const auto& [name, v] : s.regions) regions[py::str(name)] = v;
  d["regions"] = regions;
  d["steps"] = s.steps;
  d["particles"] = s.particles;
  d["contacts"] = s.contacts;
  d["sim_time"] = s.sim_time;
  d["wall_seconds"] = s.wall_seconds;
  d["run_wall_seconds"] = s.run_wall_seconds;
  d["run_steps"] = s.run_steps;
  d["deposition_time"] = s.deposition_time;
  d["settled_porosity"] = s.settled_porosity;
  d["state_hash"] = s.state_hash;
  d["complete"] = s.complete;
  d["passes"] = s.passes;
  d["settlement_depths"] = s.settlement_depths;
  d["settlement"] = s.settlement;
  d["settlement_by_pass"] = s.settlement_by_pass;
  d["layer_porosity"] = s.layer_porosity;
  d["work_excitation"] = s.work_excitation;
  d["work_drive"] = s.work_drive;
  d["power"] = s.power;
  d["sinkage"] = s.sinkage;
  d["drum_amplitude"] = s.drum_amplitude;
  d["bonds"] = s.bonds;
  d["bonds_broken"] = s.bonds_broken;
  d["breakage_ratio"] = s.breakage_ratio;
  d["energy_error"] = s.ledger.error();  // J: energy held minus energy put in since generation
  d["energy_relative_error"] = s.ledger.relative_error();
  d["h5_path"] = s.h5_path;
  d["xdmf_path"] = s.xdmf_path;
  return d;
}

// ---- the simulation ------------------------------------------------------------------------------------------
struct Callback {
  py::function fn;
  long long every = 1;  // steps
  long long next = 0;   // the step at which it is called next
};

class PySimulation {
 public:
  PySimulation(rd::Scene scene, rd::RunOptions opt, std::optional<int> threads) {
    ensure_kokkos(threads);
    {
      py::gil_scoped_release nogil;
      sim_ = std::make_unique<rd::Simulation>(std::move(scene), std::move(opt));
    }
    runtime().live.insert(this);
  }
  ~PySimulation() {
    runtime().live.erase(this);
    py::gil_scoped_release nogil;  // the output file's close may take a while
    sim_.reset();
  }
  PySimulation(const PySimulation&) = delete;
  PySimulation& operator=(const PySimulation&) = delete;

  // interpreter exit: the engine's memory goes before Kokkos does
  void release() { sim_.reset(); }

  rd::Simulation& sim() {
    if (!sim_) throw std::runtime_error("rollerdem: this simulation was released when Kokkos was finalised at interpreter exit");
    return *sim_;
  }
  rd::IEngine& engine() { return sim().engine(); }

  void start() {
    if (sim().started()) return;
    bool running = false;
    {
      py::gil_scoped_release nogil;
      running = sim_->start();
    }
    if (!running) prepared_only_ = true;
  }

  // n steps of the run phase, stopping for the callbacks due on the way
  void advance(py::object self, long long n) {
    if (in_callback_) throw std::runtime_error("rollerdem: a callback cannot advance the simulation that called it");
    start();
    if (sim().finished()) throw std::runtime_error(prepared_only_ ? "rollerdem: a prepare_only simulation ends after its deposition" : "rollerdem: the run was finished");
    if (n < 0) throw std::invalid_argument(fmt::format("rollerdem: {} steps: give 0 or more", n));
    const long long target = engine().steps_done() + n;
    // callbacks count in the run phase: those added before start() (its deposition) begin after it
    for (Callback& c : callbacks_)
      if (c.next <= engine().steps_done()) c.next = (engine().steps_done() / c.every + 1) * c.every;
    while (engine().steps_done() < target) {
      long long stop = target;
      for (const Callback& c : callbacks_) stop = std::min(stop, c.next);
      bool going = true;
      {
        py::gil_scoped_release nogil;
        going = sim_->advance_run(stop - sim_->engine().steps_done());
      }
      const long long now = engine().steps_done();
      for (std::size_t k = 0; k < callbacks_.size(); ++k) {
        Callback& c = callbacks_[k];
        if (now < c.next) continue;
        c.next = (now / c.every + 1) * c.every;
        in_callback_ = true;
        try {
          c.fn(self);
        } catch (...) {
          in_callback_ = false;
          throw;
        }
        in_callback_ = false;
      }
      if (!going) break;  // stopped by max_wall_seconds
    }
  }

  void add_callback(py::function fn, std::optional<long long> every_steps, std::optional<double> every_time) {
    if (every_steps.has_value() == every_time.has_value())
      throw std::invalid_argument("rollerdem: add_callback needs one of every_steps (steps) or every_time (simulated s)");
    Callback c;
    c.fn = std::move(fn);
    if (every_steps) {
      if (*every_steps < 1) throw std::invalid_argument(fmt::format("rollerdem: every_steps = {}: give 1 or more", *every_steps));
      c.every = *every_steps;
    } else {
      if (!(*every_time > 0.0) || !std::isfinite(*every_time))
        throw std::invalid_argument(fmt::format("rollerdem: every_time = {:g} s: give a time above 0", *every_time));
      c.every = std::max<long long>(1, std::llround(*every_time / sim().dt()));
    }
    c.next = (engine().steps_done() / c.every + 1) * c.every;
    callbacks_.push_back(std::move(c));
  }

  void run(py::object self, std::optional<double> seconds) {
    start();
    if (sim().finished()) return advance(self, 0);  // the error
    if (seconds) {
      if (!(*seconds >= 0.0) || !std::isfinite(*seconds)) throw std::invalid_argument(fmt::format("rollerdem: run({:g}): give a time of 0 s or more", *seconds));
      advance(self, std::llround(*seconds / sim().dt()));
    } else {
      advance(self, std::max<long long>(0, sim().run_target() - engine().steps_done()));
    }
  }

  py::dict finish() {
    start();
    if (!sim().finished()) {
      py::gil_scoped_release nogil;
      sim_->finish_run();
    }
    return summary_dict(sim().summary(), sim().scene().engine.dim);
  }

  // read-only NumPy view of one engine array, no copy (host spaces only)
  py::array view(py::object self, const std::string& name) {
    rd::ParticleArray pa = engine().particle_array(name);
    if (!pa.host)
      throw std::runtime_error(fmt::format("rollerdem: the engine runs on {}: its arrays are device memory; use particles() for copies in id order",
                                           engine().space_name()));
    py::dtype dt = pa.kind == 'd' ? py::dtype::of<double>() : pa.kind == 'i' ? py::dtype::of<int>() : pa.kind == 'u' ? py::dtype::of<unsigned>()
                   : pa.kind == 'q' ? py::dtype::of<long long>() : py::dtype::of<float>();
    std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(pa.rows)};
    if (pa.cols > 1) shape.push_back(pa.cols);
    py::capsule keep(new std::shared_ptr<void>(pa.keep), &release_keep);
    py::array a(dt, shape, {}, pa.data, keep);
    a.attr("setflags")(py::arg("write") = false);
    (void)self;
    return a;
  }

  py::dict particles() {
    const rd::HostSnapshot s = engine().snapshot();
    const int D = s.dim, R = D == 2 ? 1 : 3;
    const long long n = s.n;
    py::dict d;
    d["id"] = array_of(s.id, n, 1);
    d["x"] = array_of(s.x, n, D);
    d["v"] = array_of(s.v, n, D);
    d["w"] = array_of(s.w, n, R);
    d["radius"] = array_of(s.radius, n, 1);
    d["mass"] = array_of(s.mass, n, 1);
    d["material"] = array_of(s.material, n, 1);
    d["displacement"] = array_of(s.displacement, n, D);
    d["contact_force"] = array_of(s.contact_force, n, D);
    d["coordination"] = array_of(s.coordination, n, 1);
    d["contact_count"] = array_of(s.contact_count, n, 1);
    if (!s.body.empty()) d["body"] = array_of(s.body, n, 1);
    if (!s.nvert.empty()) {
      d["nvert"] = array_of(s.nvert, n, 1);
      d["angle"] = array_of(s.angle, n, 1);
      d["vertices"] = array_of(s.vertices, n, 2 * rd::kMaxPolygonVertices);
    }
    return d;
  }

  void set_values(const std::string& what, const py::object& ids_in, const py::object& values_in) {
    auto ids = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(ids_in);
    auto values = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(values_in);
    if (!ids || !values) throw py::type_error("rollerdem: ids and values must be array-like numbers");
    std::vector<long long> id(ids.data(), ids.data() + ids.size());
    std::vector<double> val(values.data(), values.data() + values.size());
    py::gil_scoped_release nogil;
    engine().set_particle_values(what, id, val);
  }

  py::dict contacts() {
    const rd::ContactSnapshot c = engine().contacts();
    const int D = c.dim;
    py::dict d;
    d["id_i"] = array_of(c.id_i, c.n, 1);
    d["id_j"] = array_of(c.id_j, c.n, 1);
    d["point"] = array_of(c.point, c.n, D);
    d["force"] = array_of(c.force, c.n, D);
    d["normal_force"] = array_of(c.normal_force, c.n, 1);
    // the unit branch i -> j, by NumPy from the pairs' centres (no loop over contacts here)
    py::module_ np = py::module_::import("numpy");
    py::array ends = array_of(c.endpoints, 2 * c.n, D).attr("reshape")(c.n, 2, D);
    py::object branch = ends.attr("__getitem__")(py::make_tuple(py::slice(py::none(), py::none(), py::none()), 1)) -
                        ends.attr("__getitem__")(py::make_tuple(py::slice(py::none(), py::none(), py::none()), 0));
    py::object len = np.attr("linalg").attr("norm")(branch, py::arg("axis") = 1, py::arg("keepdims") = true);
    d["normal"] = branch / np.attr("where")(len.attr("__gt__")(0.0), len, 1.0);
    return d;
  }

  py::object machine() {
    const rd::Roller* r = sim().roller();
    if (!r) return py::none();
    return row_dict([&](rd::Row& row) { rd::series::machine(row, r->record()); });
  }

  py::dict energy() {
    rd::IEngine& e = engine();
    const rd::EnergyReport rep = e.energies();
    const rd::EnergyLedger l = sim().energy_ledger(false);
    return row_dict([&](rd::Row& r) { rd::series::energy(r, e.time(), e.steps_done(), false, rep, l); });
  }

  py::dict measurements() {
    const rd::Scene& sc = sim().scene();
    rd::IEngine& e = engine();
    const int dim = sc.engine.dim;
    py::dict d;
    if (!sc.measures.empty()) {
      const std::vector<rd::RegionStats> st = rd::measure_regions(e, sc.measures);
      d["regions"] = row_dict([&](rd::Row& r) { rd::series::regions(r, e.time(), dim, sc.measures, st, e.num_bodies() > 0); });
    }
    if (sc.layers) {
      const rd::LayerPorosity lp = rd::layer_porosities(e, *sc.layers);
      d["layers"] = row_dict([&](rd::Row& r) { rd::series::layers(r, e.time(), dim, *sc.layers, lp); });
    }
    if (!sc.engine.walls.empty()) {
      const std::vector<double> wf = e.wall_forces();
      d["walls"] = row_dict([&](rd::Row& r) { rd::series::walls(r, e.time(), dim, wf); });
    }
    return d;
  }

  // a kept series as {column: array}, or its units as {column: units}
  py::dict series(const std::string& name, bool units) {
    const auto& kept = sim().series_kept();
    const auto it = kept.find(name);
    if (it == kept.end()) {
      std::string names;
      for (const auto& [k, v] : kept) names += (names.empty() ? "" : ", ") + k;
      throw py::key_error(fmt::format("rollerdem: no series '{}' kept (kept: {}; keep_series=False keeps none)", name, names.empty() ? "none" : names));
    }
    const rd::SeriesTable& t = it->second;
    py::dict d;
    for (std::size_t c = 0; c < t.columns.size(); ++c) {
      if (units) {
        d[py::str(t.columns[c].name)] = t.columns[c].units;
        continue;
      }
      py::array_t<double> a(static_cast<py::ssize_t>(t.rows.size()));
      for (std::size_t r = 0; r < t.rows.size(); ++r) a.mutable_data()[r] = t.rows[r][c];
      d[py::str(t.columns[c].name)] = a;
    }
    return d;
  }
  std::vector<std::string> series_names() {
    std::vector<std::string> names;
    for (const auto& [k, v] : sim().series_kept()) names.push_back(k);
    return names;
  }

 private:
  std::unique_ptr<rd::Simulation> sim_;
  std::vector<Callback> callbacks_;
  bool prepared_only_ = false, in_callback_ = false;
};

void shutdown() {
  Runtime& r = runtime();
  if (r.down) return;
  for (PySimulation* s : r.live) s->release();
  r.down = true;
  if (r.owner && Kokkos::is_initialized()) Kokkos::finalize();
}

rd::Scene scene_of(const py::object& o) {
  if (py::isinstance<rd::Scene>(o)) return o.cast<rd::Scene>();
  if (py::isinstance<py::dict>(o)) return scene_from_dict(o, "<dict>");
  if (py::isinstance<py::str>(o) || py::hasattr(o, "__fspath__")) return rd::load_scene(py::str(o).cast<std::string>());
  throw py::type_error("rollerdem: a scene is a rollerdem.Scene, a dict mirroring the TOML, or a scene file's path");
}

}  // namespace

PYBIND11_MODULE(_rollerdem, m) {
  m.doc() = "rollerdem: DEM of granular layers compacted by rollers (docs/python.md)";
  m.attr("__version__") = ROLLERDEM_VERSION;
  m.attr("git_revision") = ROLLERDEM_GIT_REVISION;
  py::register_exception<rd::SceneError>(m, "SceneError", PyExc_ValueError);
  py::register_exception<rd::SimulationError>(m, "SimulationError", PyExc_RuntimeError);

  m.def("initialize", [](std::optional<int> threads) { ensure_kokkos(threads); }, py::arg("threads") = py::none(),
        "Initialise Kokkos for this process (done by the first Simulation otherwise); threads: host threads (None: Kokkos's default).");
  m.def("threads", []() -> py::object {
    if (!runtime().up) return py::none();
    return py::int_(runtime().threads);
  }, "The host threads Kokkos runs with (None before initialisation).");

  py::class_<rd::Scene>(m, "Scene", "A validated scene (apps/scenes/README.md lists every key, its unit and range).")
      .def_static("load", &rd::load_scene, py::arg("path"), "Read and validate a TOML scene file.")
      .def_static("from_text", &rd::parse_scene, py::arg("text"), py::arg("path") = "<text>", "Validate TOML text; path names it in errors.")
      .def_static(
          "from_dict", [](py::dict d, const std::string& path) { return scene_from_dict(d, path); }, py::arg("d"),
          py::arg("path") = "<dict>", "Validate a dict mirroring the TOML (tables as dicts, arrays of tables as lists of dicts).")
      .def(
          "with_key",
          [](const rd::Scene& s, const std::string& key, py::object value) {
            const std::string v = value.is_none() ? std::string() : toml::format(to_toml(value, key));
            return rd::parse_scene(rd::set_scene_key(s.text, s.path, key, v), s.path);
          },
          py::arg("key"), py::arg("value"), "A copy with one key set (as a sweep axis does: 'roller.frequency', 'contact[1].mu'); None removes it.")
      .def_readonly("path", &rd::Scene::path)
      .def_readonly("text", &rd::Scene::text)
      .def_property_readonly("dim", [](const rd::Scene& s) { return s.engine.dim; })
      .def_property_readonly("run_time", [](const rd::Scene& s) { return s.run_time; });

  py::class_<PySimulation>(m, "Simulation")
      .def(py::init([](py::object scene, const std::string& out_dir, bool write_output, bool quiet, std::optional<int> threads,
                       const std::string& kernel, const std::string& space, bool keep_series, double max_wall_seconds) {
             rd::RunOptions opt;
             opt.out_dir = out_dir;
             opt.write_output = write_output;
             opt.quiet = quiet;
             opt.kernel = kernel;
             opt.space = space;
             opt.keep_series = keep_series;
             opt.max_wall_seconds = max_wall_seconds;
             return std::make_unique<PySimulation>(scene_of(scene), opt, threads);
           }),
           py::arg("scene"), py::arg("out_dir") = "out", py::arg("write_output") = true, py::arg("quiet") = true, py::arg("threads") = py::none(),
           py::arg("kernel") = "", py::arg("space") = "", py::arg("keep_series") = true, py::arg("max_wall_seconds") = 0.0)
      .def("start", &PySimulation::start, "Generate or load the bed, prepare and deposit it, place the roller (run() and step() do it first).")
      .def("run", [](py::object self, std::optional<double> t) { self.cast<PySimulation&>().run(self, t); }, py::arg("t") = py::none(),
           "Advance the run phase by t simulated seconds (None: to the scene's end).")
      .def("step", [](py::object self, long long n) { self.cast<PySimulation&>().advance(self, n); }, py::arg("n") = 1, "Advance n steps.")
      .def("finish", &PySimulation::finish, "End the run (last passes' rows, output closed) and return its summary.")
      .def("add_callback", &PySimulation::add_callback, py::arg("fn"), py::arg("every_steps") = py::none(), py::arg("every_time") = py::none(),
           "Call fn(sim) at every multiple of every_steps steps or of every_time simulated seconds (as a step count).")
      .def("view", [](py::object self, const std::string& name) { return self.cast<PySimulation&>().view(self, name); }, py::arg("name"),
           "Read-only NumPy view of an engine array, rows in the engine's order (view('id') names them); valid until the next step.")
      .def("particles", &PySimulation::particles, "Copies of the particle arrays in id order (any execution space).")
      .def("set_velocities", [](PySimulation& s, py::object ids, py::object v) { s.set_values("v", ids, v); }, py::arg("ids"), py::arg("v"))
      .def("set_angular_velocities", [](PySimulation& s, py::object ids, py::object w) { s.set_values("w", ids, w); }, py::arg("ids"), py::arg("w"))
      .def("set_flags", [](PySimulation& s, py::object ids, py::object f) { s.set_values("flags", ids, f); }, py::arg("ids"), py::arg("flags"),
           "Flags per particle: 0 free, 1 fixed (velocity prescribed), 2 rotation locked, 3 both.")
      .def("contacts", &PySimulation::contacts, "The particle-particle contacts of the last force evaluation.")
      .def("machine", &PySimulation::machine, "The roller's record now (as a /series/machine row), None without a roller.")
      .def("energy", &PySimulation::energy, "The energy balance now (as a /series/energy row).")
      .def("measurements", &PySimulation::measurements, "[[measure]] regions, [layers] bands and wall forces now (as their series' rows).")
      .def("series", [](PySimulation& s, const std::string& name) { return s.series(name, false); }, py::arg("name"))
      .def("series_units", [](PySimulation& s, const std::string& name) { return s.series(name, true); }, py::arg("name"))
      .def_property_readonly("series_names", &PySimulation::series_names)
      .def_property_readonly("time", [](PySimulation& s) { return s.engine().time(); })
      .def_property_readonly("steps", [](PySimulation& s) { return s.engine().steps_done(); })
      .def_property_readonly("dt", [](PySimulation& s) { return s.sim().dt(); })
      .def_property_readonly("num_particles", [](PySimulation& s) { return s.engine().num_particles(); })
      .def_property_readonly("dim", [](PySimulation& s) { return s.engine().config().dim; })
      .def_property_readonly("kernel", [](PySimulation& s) { return s.engine().kernel_name(); })
      .def_property_readonly("space", [](PySimulation& s) { return s.engine().space_name(); })
      .def_property_readonly("started", [](PySimulation& s) { return s.sim().started(); })
      .def_property_readonly("finished", [](PySimulation& s) { return s.sim().finished(); })
      .def_property_readonly("state_hash", [](PySimulation& s) {
        py::gil_scoped_release nogil;
        return s.engine().state_hash();
      });
}
