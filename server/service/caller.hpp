// Who makes a request: the user the server authenticated (service/
// token_table.hpp), or "local" on a server without --auth-tokens. The job
// backend owns every job by its caller: a user sees, reads, cancels and
// downloads only their own jobs (another user's job is NOT_FOUND, so its
// existence is not revealed); an admin sees everyone's.
#pragma once

#include <string>

#include "store/job_store.hpp"

namespace sonodem::service {

struct Caller {
  std::string user = store::kLocalOwner;
  bool admin = false;

  // Whether this caller may see a job owned by `owner`.
  bool may_see(const std::string& owner) const { return admin || owner == user; }
};

}  // namespace sonodem::service
