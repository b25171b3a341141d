#include "server/sessions/job_files.h"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <system_error>
#include <utility>
#include <vector>

#include "server/io/atomic_file.h"
#include "server/io/presets.h"

namespace gran {

using nlohmann::json;
namespace fs = std::filesystem;

JobFiles::JobFiles(std::string data_dir, std::string dir, char prefix, std::string noun,
                   char legacy_prefix)
    : data_dir_(std::move(data_dir)), dir_(std::move(dir)), noun_(std::move(noun)),
      prefix_(prefix), legacy_prefix_(legacy_prefix) {}

std::uint64_t JobFiles::number_of(const std::string& id) const {
  if (id.size() < 2 || id[0] != prefix_ || id[1] == '0') return 0;  // s01 is not s1
  std::uint64_t n = 0;
  const char* last = id.data() + id.size();
  const auto [end, ec] = std::from_chars(id.data() + 1, last, n);
  return ec == std::errc() && end == last ? n : 0;
}

std::string JobFiles::note(std::string problem) const {
  std::lock_guard lock(problem_mu_);
  problem_ = problem;
  return problem;
}

std::string JobFiles::problem() const {
  std::lock_guard lock(problem_mu_);
  if (!problem_.empty() && writable(dir())) problem_.clear();  // the dir takes writes again
  return problem_;
}

std::string JobFiles::save_next(std::uint64_t next) const {
  if (!enabled()) return "";
  try {
    fs::create_directories(dir());
    write_file_atomically(dir() / "next_id.json", json{{"next", next}}.dump() + "\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "granserve: %s/next_id.json not written: %s\n", dir_.c_str(), e.what());
    return note((dir() / "next_id.json").string() + " not written: " + e.what());
  }
  return note("");
}

nlohmann::ordered_json JobFiles::header(const JobBase& job) {
  const bool unfinished = job.state == "queued" || job.state == "running";
  return {{"version", 1},
          {"id", job.id},
          {"preset", job.preset},
          {"state", unfinished ? "queued" : job.state},
          {"error", job.error},
          {"seconds", job.seconds}};
}

std::string JobFiles::save(const JobBase& job, const nlohmann::ordered_json& doc) const {
  if (!enabled() || job.deleted) return "";
  try {
    fs::create_directories(dir());
    write_file_atomically(file_of(job.id), doc.dump() + "\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "granserve: %s %s not saved: %s\n", noun_.c_str(), job.id.c_str(),
                 e.what());
    return note(noun_ + " " + job.id + " not saved: " + e.what());
  }
  return note("");
}

std::string JobFiles::remove(const std::string& id) const {
  if (!enabled()) return "";
  std::error_code ec;
  fs::remove(file_of(id), ec);
  if (ec) return note(file_of(id).string() + " not removed: " + ec.message());
  return "";
}

JobFiles::Restored JobFiles::restore_each(
    std::ostream& log,
    const std::function<void(const json& doc, const JobBase& header)>& restore) const {
  Restored out;
  if (!enabled()) return out;
  std::error_code ec;
  if (!fs::is_directory(dir(), ec)) return out;
  std::vector<fs::path> files;
  for (const auto& f : fs::directory_iterator(dir(), ec))
    if (f.path().extension() == ".json" && f.path().filename() != "next_id.json")
      files.push_back(f.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    try {
      json doc = read_json_file(file);
      if (doc.at("version") != 1)
        throw std::runtime_error("version " + doc.at("version").dump() + ", allowed 1");
      const std::string saved_id = doc.at("id").get<std::string>();
      if (file.stem() != saved_id)
        throw std::runtime_error("id " + saved_id + " is not the file's name");
      // An id of an older granserve ("s3" for a sweep) is the same job, now "w3".
      std::string id = saved_id;
      const bool legacy = legacy_prefix_ != 0 && id.size() >= 2 && id[0] == legacy_prefix_;
      if (legacy) id[0] = prefix_;
      const std::uint64_t number = number_of(id);
      if (number == 0 || id != id_of(number))
        throw std::runtime_error("id " + saved_id + " is not one of a " + noun_);
      if (legacy) {
        if (fs::exists(file_of(id)))
          throw std::runtime_error("its new name " + file_of(id).filename().string() + " is taken");
        doc["id"] = id;
        write_file_atomically(file_of(id), doc.dump() + "\n");
        fs::remove(file);
        log << "granserve: " << noun_ << " " << saved_id << " is now " << id << " ("
            << file_of(id).string() << ")\n";
      }
      JobBase header;
      header.number = number;
      header.id = id;
      header.preset = doc.at("preset").get<std::string>();
      header.state = doc.at("state").get<std::string>();
      header.error = doc.at("error").get<std::string>();
      header.seconds = doc.at("seconds").get<double>();
      if (header.state != "queued" && header.state != "done" && header.state != "failed" &&
          header.state != "cancelled")
        throw std::runtime_error("state \"" + header.state + "\"");
      restore(doc, header);
      out.next = std::max(out.next, number + 1);
      ++out.jobs;
    } catch (const std::exception& e) {
      fs::path bad = file;
      bad += ".unreadable";
      fs::rename(file, bad, ec);
      log << "granserve: " << noun_ << " file " << file.string() << " cannot be restored ("
          << e.what() << "); kept as " << bad.string() << "\n";
    }
  }
  // Ids are never reused: the highest ever given is kept beside the jobs.
  try {
    const json next = read_json_file(dir() / "next_id.json");
    out.next = std::max(out.next, next.at("next").get<std::uint64_t>());
  } catch (const std::exception&) {
  }
  return out;
}

}  // namespace gran
