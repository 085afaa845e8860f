#!/usr/bin/env bash
# Makes the DDS Security files of one cimarl run (OMG DDS Security, Cyclone's plugins):
# a CA, one identity per role, the signed governance and one signed permissions document
# per role. Pass the directory to every role with `--secure DIR` (deploy/multihost.md).
set -euo pipefail

usage() {
  cat <<'EOF'
usage: deploy/make-security.sh DIR [--roles ROLE,...] [--days N] [--force]

Writes into DIR (created; refused if it exists and is not empty, unless --force; refused
if DIR or anything in it is a symbolic link, not yours, or a folder writable by others):
  ca.pem, ca.key           the CA (ECDSA prime256v1). It is both the identity CA and the
                           permissions CA. ca.key signs everything: keep it off the hosts.
  governance.xml, .p7s     domains 0..230 (the most Cyclone accepts): no unauthenticated
                           participants, join access control; discovery, liveliness,
                           RTPS messages and data ENCRYPTed; read and write access
                           control on the cimarl topics
  ROLE/cert.pem, key.pem   the role's identity (CN=cimarl-ROLE, O=cimarl), key mode 0600
  ROLE/permissions.xml, .p7s   what the role may publish and subscribe, nothing else
The .p7s files are S/MIME-signed by the CA (what Cyclone reads).

Roles (default replay,learner,worker,launcher) and their grants:
  worker    publishes transitions, status, worker_progress; subscribes policy_weights,
            insert_budget
  replay    publishes sample_batches, status, insert_budget; subscribes transitions,
            sample_requests
  learner   publishes sample_requests, policy_weights, status; subscribes sample_batches,
            status, worker_progress
  launcher  subscribes status
The control topics have one writing role each: insert_budget replay, worker_progress worker.
  observer  subscribes every topic, publishes nothing (monitoring; used by the tests)
Several processes may share one role's identity (e.g. all workers).

options:
  --roles LIST   comma-separated roles from the list above
  --days N       validity of the certificates and permissions in days (default 365)
  --force        write into an existing non-empty DIR (its files are replaced)
  -h, --help     this text
EOF
}

die() {
  echo "make-security: $*" >&2
  exit 1
}

dir=""
roles="replay,learner,worker,launcher"
days=365
force=0
while [ $# -gt 0 ]; do
  case "$1" in
    -h | --help) usage; exit 0 ;;
    --roles) [ $# -ge 2 ] || die "--roles needs a value"; roles="$2"; shift 2 ;;
    --roles=*) roles="${1#--roles=}"; shift ;;
    --days) [ $# -ge 2 ] || die "--days needs a value"; days="$2"; shift 2 ;;
    --days=*) days="${1#--days=}"; shift ;;
    --force) force=1; shift ;;
    -*) die "unknown option '$1' (see --help)" ;;
    *) [ -z "$dir" ] || die "one DIR only, got '$dir' and '$1'"; dir="$1"; shift ;;
  esac
done
[ -n "$dir" ] || { usage >&2; exit 2; }
[[ "$days" =~ ^[1-9][0-9]*$ ]] || die "--days must be a positive integer, got '$days'"
command -v openssl >/dev/null || die "openssl not found (deploy/install-deps.sh installs it)"

# The topics of idl/cimarl.idl (common/dds/topics.cc) and who writes and reads them.
topics="cimarl/transitions cimarl/sample_requests cimarl/sample_batches cimarl/policy_weights cimarl/status"
topics="$topics cimarl/insert_budget cimarl/worker_progress" # control: one writing role each
publishes() {
  case "$1" in
    worker) echo "cimarl/transitions cimarl/status cimarl/worker_progress" ;;
    replay) echo "cimarl/sample_batches cimarl/status cimarl/insert_budget" ;;
    learner) echo "cimarl/sample_requests cimarl/policy_weights cimarl/status" ;;
    launcher | observer) echo "" ;;
  esac
}
subscribes() {
  case "$1" in
    worker) echo "cimarl/policy_weights cimarl/insert_budget" ;;
    replay) echo "cimarl/transitions cimarl/sample_requests" ;;
    learner) echo "cimarl/sample_batches cimarl/status cimarl/worker_progress" ;;
    launcher) echo "cimarl/status" ;;
    observer) echo "$topics" ;;
  esac
}

IFS=',' read -r -a role_list <<<"$roles"
[ ${#role_list[@]} -gt 0 ] || die "--roles is empty"
for r in "${role_list[@]}"; do
  case "$r" in
    worker | replay | learner | launcher | observer) ;;
    *) die "unknown role '$r' in --roles (worker, replay, learner, launcher, observer)" ;;
  esac
done

# Nothing is written through a symbolic link or into a folder someone else can write: keys
# planted as links (DIR/worker/key.pem -> another user's file) would be overwritten.
uid=$(id -u)
check_folder() { # a real folder of the caller's, not writable by group or others
  [ ! -L "$1" ] || die "$1 is a symbolic link; refused"
  [ -d "$1" ] || die "$1 exists and is not a directory"
  local owner mode
  owner=$(stat -c %u "$1")
  mode=$(stat -c %a "$1")
  [ "$owner" = "$uid" ] || die "$1 is owned by uid $owner, not by you (uid $uid); refused"
  [ $((8#$mode & 8#022)) -eq 0 ] || die "$1 is writable by group or others (mode $mode); refused"
}
if [ -L "$dir" ]; then die "$dir is a symbolic link; refused"; fi
if [ -e "$dir" ]; then
  check_folder "$dir"
  if [ -n "$(ls -A "$dir")" ]; then
    [ "$force" -eq 1 ] || die "$dir exists and is not empty (pass --force to replace its files)"
    link=$(find "$dir" -type l -print -quit)
    [ -z "$link" ] || die "$link is a symbolic link; refused (nothing is written through one)"
    foreign=$(find "$dir" ! -user "$uid" -print -quit)
    [ -z "$foreign" ] || die "$foreign is not yours (uid $uid); refused"
    open=$(find "$dir" -type d -perm /022 -print -quit)
    [ -z "$open" ] || die "$open is writable by group or others; refused"
    other=$(find "$dir" -mindepth 1 ! -type d ! -type f -print -quit)
    [ -z "$other" ] || die "$other is not a regular file; refused"
  fi
else
  mkdir -p "$(dirname "$dir")"
  mkdir -m 0700 "$dir" || die "cannot create $dir"
  check_folder "$dir" # made by someone else between the test and mkdir: refused
fi
umask 077 # keys are created 0600; certificates and documents are made readable below

# Certificates: the CA signs the role identities. Dates for the permissions documents.
not_before=$(date -u -d "-1 day" +%Y-%m-%dT%H:%M:%S) # a day of slack for clocks behind
not_after=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)

openssl ecparam -name prime256v1 -genkey -noout -out "$dir/ca.key" 2>/dev/null
openssl req -x509 -new -key "$dir/ca.key" -sha256 -days "$days" -subj "/O=cimarl/CN=cimarl CA" \
  -out "$dir/ca.pem"

sign() { # sign IN.xml OUT.p7s: S/MIME, signed by the permissions CA (the same CA)
  openssl smime -sign -text -in "$1" -out "$2" -signer "$dir/ca.pem" -inkey "$dir/ca.key"
}

domains='<domains><id_range><min>0</min><max>230</max></id_range></domains>'

{
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      $domains
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
EOF
  for t in $topics; do
    cat <<EOF
        <topic_rule>
          <topic_expression>$t</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
EOF
  done
  cat <<EOF
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
} >"$dir/governance.xml"
sign "$dir/governance.xml" "$dir/governance.p7s"

topic_list() { # <topics><topic>a</topic>...</topics> of a space-separated list
  printf '<topics>'
  for t in $1; do printf '<topic>%s</topic>' "$t"; done
  printf '</topics>'
}

for r in "${role_list[@]}"; do
  if [ -e "$dir/$r" ]; then check_folder "$dir/$r"; else mkdir -m 0700 "$dir/$r"; fi
  openssl ecparam -name prime256v1 -genkey -noout -out "$dir/$r/key.pem" 2>/dev/null
  openssl req -new -key "$dir/$r/key.pem" -subj "/O=cimarl/CN=cimarl-$r" -out "$dir/$r/cert.csr"
  openssl x509 -req -in "$dir/$r/cert.csr" -CA "$dir/ca.pem" -CAkey "$dir/ca.key" \
    -CAcreateserial -CAserial "$dir/ca.srl" -days "$days" -sha256 -out "$dir/$r/cert.pem" 2>/dev/null
  rm -f "$dir/$r/cert.csr"
  pub=$(publishes "$r")
  sub=$(subscribes "$r")
  {
    cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="cimarl_$r">
      <subject_name>CN=cimarl-$r,O=cimarl</subject_name>
      <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>
      <allow_rule>
        $domains
EOF
    [ -z "$pub" ] || echo "        <publish>$(topic_list "$pub")</publish>"
    [ -z "$sub" ] || echo "        <subscribe>$(topic_list "$sub")</subscribe>"
    cat <<EOF
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  } >"$dir/$r/permissions.xml"
  sign "$dir/$r/permissions.xml" "$dir/$r/permissions.p7s"
  chmod 0755 "$dir/$r"
  chmod 0644 "$dir/$r/cert.pem" "$dir/$r/permissions.xml" "$dir/$r/permissions.p7s"
  chmod 0600 "$dir/$r/key.pem"
done
chmod 0600 "$dir/ca.key" "$dir/ca.srl"
chmod 0644 "$dir/ca.pem" "$dir/governance.xml" "$dir/governance.p7s"
chmod 0755 "$dir"
echo "make-security: wrote $dir (CA, governance, roles ${roles}); pass --secure $dir"
