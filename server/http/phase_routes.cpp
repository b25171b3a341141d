// /api/phase-diagrams: the HTTP face of PhaseJobs (server/sessions/phase_jobs.h).
#include "server/http/api_errors.h"
#include "server/http/http_query.h"
#include "server/http/routes.h"
#include "server/io/json_reader.h"
#include "server/sessions/phase_jobs.h"

namespace gran {

using nlohmann::json;

void install_phase_routes(const AddRoute& route, PhaseJobs& jobs) {
  PhaseJobs* p = &jobs;
  route("POST", "/api/phase-diagrams", [p](const httplib::Request& req, httplib::Response& res) {
    check_query(req, {});
    const json status = p->create(parse_json_object(req.body));
    res.set_header("Location", "/api/phase-diagrams/" + status["id"].get<std::string>());
    send_json(res, 202, status);
  });
  route("GET", "/api/phase-diagrams", [p](const httplib::Request& req, httplib::Response& res) {
    check_query(req, {});
    send_json(res, 200, {{"phase_diagrams", p->list()}, {"max_jobs", p->max_jobs()}});
  });
  route("GET", "/api/phase-diagrams/([^/]+)",
        [p](const httplib::Request& req, httplib::Response& res) {
          check_query(req, {});
          send_json(res, 200, p->get(req.matches[1]));
        });
  route("DELETE", "/api/phase-diagrams/([^/]+)",
        [p](const httplib::Request& req, httplib::Response& res) {
          check_query(req, {});
          p->remove(req.matches[1]);
          res.status = 204;
        });
}

}  // namespace gran
