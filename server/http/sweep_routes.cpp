// /api/sweeps: the HTTP face of SweepJobs (server/sessions/sweep_jobs.h).
#include "server/http/api_errors.h"
#include "server/http/http_query.h"
#include "server/http/routes.h"
#include "server/io/json_reader.h"
#include "server/sessions/sweep_jobs.h"

namespace gran {

using nlohmann::json;

void install_sweep_routes(const AddRoute& route, SweepJobs& jobs) {
  SweepJobs* p = &jobs;
  route("POST", "/api/sweeps", [p](const httplib::Request& req, httplib::Response& res) {
    check_query(req, {});
    const json status = p->create(parse_json_object(req.body));
    res.set_header("Location", "/api/sweeps/" + status["id"].get<std::string>());
    send_json(res, 202, status);
  });
  route("GET", "/api/sweeps", [p](const httplib::Request& req, httplib::Response& res) {
    check_query(req, {});
    send_json(res, 200,
              {{"sweeps", p->list()},
               {"max_sweeps", p->max_sweeps()},
               {"max_points", p->max_points()}});
  });
  route("GET", "/api/sweeps/([^/]+)", [p](const httplib::Request& req, httplib::Response& res) {
    const Query q(req, {"format"});
    if (q.choice("format", "json", {"json", "csv"}) == "csv") {
      res.status = 200;
      res.set_content(p->csv(req.matches[1]), "text/csv");
      return;
    }
    send_json(res, 200, p->get(req.matches[1]));
  });
  route("DELETE", "/api/sweeps/([^/]+)", [p](const httplib::Request& req, httplib::Response& res) {
    check_query(req, {});
    p->remove(req.matches[1]);
    res.status = 204;
  });
}

}  // namespace gran
