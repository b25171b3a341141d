// The query string of a REST call, read from the request's URL only.
//
// httplib merges the keys of a form-encoded body (what curl -d sends without a
// Content-Type) into Request::params, so a JSON body sent that way looked like
// an unknown query parameter. Every route checks its query here instead.
#pragma once

#include <initializer_list>

namespace httplib {
struct Request;
}

namespace gran {

/// ApiError 400 naming the first key of the URL's query outside `allowed`
/// and listing the allowed ones ("_", a cache-buster, is always allowed).
void check_query(const httplib::Request& req, std::initializer_list<const char*> allowed);

}  // namespace gran
