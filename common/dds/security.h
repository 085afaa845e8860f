// DDS Security (OMG, Cyclone's auth/access-control/crypto plugins) for one role of a run:
// the files of its identity in a directory made by deploy/make-security.sh, and the
// <Security> element of the Cyclone configuration that uses them.
//
// Directory layout (one CA is both the identity CA and the permissions CA):
//   DIR/ca.pem  DIR/governance.p7s  DIR/<role>/{cert.pem,key.pem,permissions.p7s}
#pragma once

#include <string>

namespace cimarl::dds {

struct SecurityFiles {
  std::string role;  // "worker", "replay", "learner", "launcher", "observer" ...
  std::string identity_ca;
  std::string identity_certificate;
  std::string private_key;
  std::string governance;
  std::string permissions_ca;
  std::string permissions;

  // The files of `role` in `dir` (absolute paths). Throws DdsError if the role name or a
  // path holds characters that cannot go into the XML unescaped.
  static SecurityFiles in_directory(const std::string& dir, const std::string& role);

  // Throws DdsError naming the first file that is missing or unreadable, and the role.
  void check_readable() const;
};

// <Security> with Authentication, AccessControl and Cryptographic, files as `file:` URIs;
// `indent` spaces before each line. Cyclone's default plugin libraries are used.
std::string security_xml(const SecurityFiles& files, int indent);

// A whole configuration fragment holding only the <Security> element for any domain id;
// Cyclone merges it into the configuration before it in a comma-separated list.
std::string security_fragment_xml(const SecurityFiles& files);

}  // namespace cimarl::dds
