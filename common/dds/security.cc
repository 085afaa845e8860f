#include "common/dds/security.h"

#include <unistd.h>

#include <cctype>
#include <filesystem>
#include <sstream>

#include "common/dds/error.h"

namespace cimarl::dds {
namespace {

// Paths go into XML text and a comma-separated Cyclone URI list: refuse what needs escaping.
void validate_path(const std::string& path, const std::string& what) {
  for (const char c : path) {
    if (c == '<' || c == '>' || c == '&' || c == '"' || c == '\'' || c == ',' ||
        std::iscntrl(static_cast<unsigned char>(c))) {
      throw DdsError(what + " '" + path + "' contains the character '" + c +
                     "', which a Cyclone configuration cannot hold; use another directory");
    }
  }
}

void validate_role(const std::string& role) {
  if (role.empty()) throw DdsError("security role is empty");
  for (const char c : role) {
    const bool ok = std::islower(static_cast<unsigned char>(c)) ||
                    std::isdigit(static_cast<unsigned char>(c)) || c == '_' || c == '-';
    if (!ok) {
      throw DdsError("security role '" + role + "' contains the character '" + c +
                     "' (roles are lower-case names: worker, replay, learner, launcher ...)");
    }
  }
}

}  // namespace

SecurityFiles SecurityFiles::in_directory(const std::string& dir, const std::string& role) {
  if (dir.empty()) throw DdsError("--secure: the security directory is empty");
  validate_role(role);
  const std::filesystem::path base = std::filesystem::absolute(dir).lexically_normal();
  validate_path(base.string(), "security directory");
  SecurityFiles f;
  f.role = role;
  f.identity_ca = (base / "ca.pem").string();
  f.permissions_ca = f.identity_ca;  // make-security.sh: one CA for identities and permissions
  f.governance = (base / "governance.p7s").string();
  f.identity_certificate = (base / role / "cert.pem").string();
  f.private_key = (base / role / "key.pem").string();
  f.permissions = (base / role / "permissions.p7s").string();
  return f;
}

void SecurityFiles::check_readable() const {
  const std::pair<const char*, const std::string*> files[] = {
      {"identity CA", &identity_ca},       {"identity certificate", &identity_certificate},
      {"private key", &private_key},       {"governance", &governance},
      {"permissions CA", &permissions_ca}, {"permissions", &permissions},
  };
  for (const auto& [what, path] : files) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(*path, ec)) {
      throw DdsError("DDS Security " + std::string(what) + " of role '" + role + "': " + *path +
                     " does not exist (make the directory with deploy/make-security.sh DIR "
                     "--roles ...," +
                     role + ")");
    }
    if (::access(path->c_str(), R_OK) != 0) {
      throw DdsError("DDS Security " + std::string(what) + " of role '" + role + "': " + *path +
                     " is not readable by this user");
    }
  }
}

std::string security_xml(const SecurityFiles& files, int indent) {
  const std::string p(static_cast<size_t>(indent), ' ');
  std::ostringstream xml;
  xml << p << "<Security>\n"
      << p << "  <Authentication>\n"
      << p << "    <IdentityCertificate>file:" << files.identity_certificate
      << "</IdentityCertificate>\n"
      << p << "    <IdentityCA>file:" << files.identity_ca << "</IdentityCA>\n"
      << p << "    <PrivateKey>file:" << files.private_key << "</PrivateKey>\n"
      << p << "  </Authentication>\n"
      << p << "  <AccessControl>\n"
      << p << "    <Governance>file:" << files.governance << "</Governance>\n"
      << p << "    <PermissionsCA>file:" << files.permissions_ca << "</PermissionsCA>\n"
      << p << "    <Permissions>file:" << files.permissions << "</Permissions>\n"
      << p << "  </AccessControl>\n"
      << p << "  <Cryptographic/>\n"
      << p << "</Security>\n";
  return xml.str();
}

std::string security_fragment_xml(const SecurityFiles& files) {
  return "<CycloneDDS xmlns=\"https://cdds.io/config\">\n  <Domain id=\"any\">\n" +
         security_xml(files, 4) + "  </Domain>\n</CycloneDDS>\n";
}

}  // namespace cimarl::dds
