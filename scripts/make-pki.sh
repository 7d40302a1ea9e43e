#!/usr/bin/env bash
# A development PKI for DDS Security (Cyclone DDS 0.10.2, OpenSSL 3): what `suspd --security
# DIR --identity NAME` and `susp --security DIR --identity NAME ...` read.
#
#   scripts/make-pki.sh [--force] [--test-material] [--vehicles V1,V2,...] DIR
#                       [NAME[:ROLE[:V1,V2,...]] ...]
#
# Makes, in DIR:
#   identity_ca.pem, identity_ca.key.pem        the identity CA (signs participant certificates)
#   permissions_ca.pem, permissions_ca.key.pem  a SEPARATE permissions CA (signs governance and
#                                               permissions). Two CAs, never one: with one CA
#                                               for both, Cyclone 0.10.2 accepts a permissions
#                                               file that a participant signed with its own
#                                               identity certificate (CVE-2023-24011)
#   governance.p7s         the default: authentication and access control on every topic,
#                          data encrypted (AES-GCM), submessages signed, discovery and
#                          liveliness encrypted, unauthenticated participants refused
#   governance-sign.p7s    the same, with data and submessages signed only (not encrypted)
#   governance-auth.p7s    authentication and access control only: no protection of the
#                          traffic itself (the cost of the handshake and checks alone)
#   identities/NAME/       key.pem, cert.pem (subject CN=NAME,OU=ROLE,O=suspftc, issued by
#                          the identity CA; description=V1 V2 ... too for an identity of some
#                          vehicles), permissions.xml and permissions.p7s (signed by the
#                          permissions CA), role (the role's name), vehicles (the ids, one a
#                          line, or "all")
#
# Identities: suspd, operator, controller and viewer always, plus each NAME given (ROLE one of
# suspd, operator, controller, viewer; default viewer). What each role may do (topic names
# from the topic table in common/include/suspftc/dds/messages.hpp):
#   suspd       publishes state, ack, event, status; subscribes fault, control, actuator and
#               status (another server of its vehicle id: one server per id on a domain)
#   operator    publishes fault and control commands; subscribes every topic
#   controller  publishes actuator commands; subscribes state, ack and status (status: to find
#               the vehicle and see that it is in external mode before it drives it)
#   viewer      subscribes state, ack, event, status; publishes nothing
#
# Vehicles. The command topics (fault, control, actuator) travel in a partition per vehicle,
# "vehicle.ID" (the prefix from kVehiclePartitionPrefix in messages.hpp); state, ack, event and
# status in the default partition, which every role reads for every vehicle. An operator or a
# controller may command every vehicle (its grant: partition "vehicle.*"), or only the
# vehicles listed after its role (alice:operator:car1,car3) or with --vehicles (for every NAME
# of the run without a list of its own): its grant names those partitions only, and its
# certificate's subject says them (description=car1 car3), which the server checks again for
# every command (docs/security.md). Vehicle ids: letters, digits, '_', '.' or '-'. suspd and
# viewer identities are for every vehicle.
#
# Re-running keeps every existing key and certificate (and so what the CAs signed stays
# valid); governance and permissions are signed again. --force makes new keys and
# certificates. Domain ids 0-230 (Cyclone 0.10.2's documents take no larger one).
#
# --test-material (tests only, never for a deployment) adds what the attack tests need:
#   identities/rogue       role viewer, but its permissions (signed by the real permissions CA)
#                          allow publishing every command topic: a misconfiguration that the
#                          server's own role check must still catch
#   attack/cve/            the CVE-2023-24011 layout: the viewer's real certificate and key,
#                          permissions granting everything signed with the viewer's own
#                          identity certificate, the identity CA as its permissions CA
#   attack/wrong_ca/       the viewer's real certificate and key, permissions granting
#                          everything signed by another CA, which it also trusts
#   attack/expired/        an operator identity whose certificate (from the real identity CA)
#                          expired in 2021, with valid permissions
#   attack/single_ca/      what the two CAs prevent: one CA for both, suspd, operator and
#                          viewer from it, and identities/viewer/forged.p7s, everything granted
#                          and signed with the viewer's own certificate (CVE-2023-24011)
# Each attack/X folder has the layout of DIR, so `--security DIR/attack/X` can be tried.
set -euo pipefail

usage() {
  echo "usage: make-pki.sh [--force] [--test-material] [--vehicles V1,V2,...] DIR [NAME[:ROLE[:V1,V2,...]] ...]" >&2
  echo "  ROLE: suspd | operator | controller | viewer (default viewer)" >&2
  echo "  vehicles (operator, controller): the ids it may command; default every vehicle" >&2
  exit 2
}

force=0
test_material=0
vehicles_opt=""
args=()
while (($#)); do
  case "$1" in
    --force) force=1 ;;
    --test-material) test_material=1 ;;
    --vehicles)
      (($# >= 2)) || { echo "make-pki: --vehicles needs a list of vehicle ids, e.g. --vehicles car1,car3" >&2; usage; }
      vehicles_opt=$2
      shift
      ;;
    -h | --help) usage ;;
    -*) echo "make-pki: unknown option $1 (expected --force, --test-material, --vehicles)" >&2; usage ;;
    *) args+=("$1") ;;
  esac
  shift
done
((${#args[@]} >= 1)) || usage
dir=${args[0]}
root=$(cd "$(dirname "$0")/.." && pwd)
messages="$root/common/include/suspftc/dds/messages.hpp"
command -v openssl >/dev/null || { echo "make-pki: openssl not found (apt-get install openssl)" >&2; exit 1; }

# The topic names, from the one topic table of the code.
topic() {
  local name
  name=$(grep -o "k$1Topic{\"[^\"]*\"" "$messages" | sed 's/.*{"\(.*\)"/\1/')
  [[ -n $name ]] || { echo "make-pki: no k$1Topic in $messages" >&2; exit 1; }
  echo "$name"
}
T_STATE=$(topic State)
T_ACTUATOR=$(topic Actuator)
T_FAULT=$(topic Fault)
T_CONTROL=$(topic Control)
T_ACK=$(topic Ack)
T_EVENT=$(topic Event)
T_STATUS=$(topic Status)
PREFIX=$(grep -o 'kVehiclePartitionPrefix\[\] = "[^"]*"' "$messages" | sed 's/.*= "\(.*\)"/\1/')
[[ -n $PREFIX ]] || { echo "make-pki: no kVehiclePartitionPrefix in $messages" >&2; exit 1; }
COMMAND_TOPICS=" $T_FAULT $T_CONTROL $T_ACTUATOR "

# vehicle_list "V1,V2" WHERE: the ids, separated by spaces, each checked; "" for "" (all).
vehicle_list() {
  local v out=() ids
  [[ -z $1 ]] && return 0
  IFS=, read -ra ids <<<"$1"
  [[ $1 == *, ]] && ids+=("")
  for v in "${ids[@]}"; do
    [[ $v =~ ^[A-Za-z0-9_.-]+$ ]] || {
      echo "make-pki: $2: vehicle id '$v': expected letters, digits, '_', '.' or '-', ids separated by commas" >&2
      exit 2
    }
    [[ " ${out[*]} " == *" $v "* ]] && { echo "make-pki: $2: vehicle id '$v' is given twice; expected distinct ids" >&2; exit 2; }
    out+=("$v")
  done
  echo "${out[*]}"
}
[[ -n $vehicles_opt ]] && vehicle_list "$vehicles_opt" "--vehicles $vehicles_opt" >/dev/null

# NAME:ROLE:VEHICLES, VEHICLES the ids separated by commas ("" every vehicle).
identities=("suspd:suspd:" "operator:operator:" "controller:controller:" "viewer:viewer:")
((${#args[@]} >= 2)) || [[ -z $vehicles_opt ]] || {
  echo "make-pki: --vehicles $vehicles_opt: no NAME given; expected the identities it applies to after DIR" >&2
  exit 2
}
for a in "${args[@]:1}"; do
  name=${a%%:*}
  role=viewer
  vehicles=$vehicles_opt
  rest=""
  [[ $a == *:* ]] && rest=${a#*:}
  if [[ -n $rest ]]; then
    role=${rest%%:*}
    [[ $rest == *:* ]] && vehicles=${rest#*:}
  fi
  [[ $name =~ ^[A-Za-z0-9_.-]+$ ]] || {
    echo "make-pki: identity '$name': expected letters, digits, '_', '.' or '-'" >&2
    exit 2
  }
  case "$role" in
    suspd | operator | controller | viewer) ;;
    *) echo "make-pki: $a: role '$role' is not a role; expected suspd, operator, controller or viewer" >&2; exit 2 ;;
  esac
  if [[ -n $vehicles && $role != operator && $role != controller ]]; then
    echo "make-pki: $a: a $role is for every vehicle; expected vehicles for an operator or a controller only" >&2
    exit 2
  fi
  [[ $a == *:*:* && -z $vehicles ]] && {
    echo "make-pki: $a: an empty list of vehicles; expected ids separated by commas (or no ':' for every vehicle)" >&2
    exit 2
  }
  vehicle_list "$vehicles" "$a" >/dev/null
  identities+=("$name:$role:$vehicles")
done

mkdir -p "$dir/identities"
dir=$(cd "$dir" && pwd)
days=3650
# A day back: a grant is refused while "now" is at or before not_before.
not_before=$(date -u -d "-1 day" +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)
# Domains the documents cover: 0-230, all that Cyclone 0.10.2's governance and permissions
# parser accepts (it refuses a larger id in a document: "failed in data callback").
DOMAINS="<domains><id_range><min>0</min><max>230</max></id_range></domains>"

# A key: kept when it exists (unless --force). made=1 when it was made now: what it signed or
# what certifies it must be made again.
made=0
key() {
  made=0
  if ((force)) || [[ ! -s $1 ]]; then
    openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$1" 2>/dev/null
    chmod 600 "$1"
    made=1
  fi
}

# ca NAME SUBJECT: DIR/NAME.pem from DIR/NAME.key.pem. A CA's certificate is kept with its key:
# the signatures made with it (the documents of identities not named this time) stay valid.
ca() {
  key "$dir/$1.key.pem"
  if ((made)) || [[ ! -s $dir/$1.pem ]]; then
    openssl req -x509 -new -key "$dir/$1.key.pem" -subj "$2" -days "$days" -sha256 \
      -addext basicConstraints=critical,CA:TRUE \
      -out "$dir/$1.pem"
    ca_made=1
  fi
}
ca_made=0

leaf_ext=$(mktemp)
trap 'rm -f "$leaf_ext"' EXIT
printf 'basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\n' >"$leaf_ext"

# cert KEY SUBJECT CA_PEM CA_KEY OUT
cert() {
  local csr
  csr=$(mktemp)
  openssl req -new -key "$1" -subj "$2" -out "$csr"
  openssl x509 -req -in "$csr" -CA "$3" -CAkey "$4" -set_serial "0x$(openssl rand -hex 8)" \
    -days "$days" -sha256 -extfile "$leaf_ext" -out "$5" 2>/dev/null
  rm -f "$csr"
}

subject_of() { openssl x509 -in "$1" -noout -subject -nameopt RFC2253 | sed 's/^subject=//'; }

# smime IN OUT SIGNER_PEM SIGNER_KEY: a document signed as Cyclone 0.10.2 reads it.
smime() { openssl smime -sign -in "$1" -text -out "$2" -signer "$3" -inkey "$4"; }

topics_xml() {
  local t out="<topics>"
  for t in "$@"; do out+="<topic>$t</topic>"; done
  echo "$out</topics>"
}
# criteria publish|subscribe "VEHICLES" TOPIC...: the command topics in the partitions of
# VEHICLES (ids separated by spaces; "" every vehicle: the pattern PREFIX*), the others in the
# default partition only. Cyclone 0.10.2's access control matches each partition of an
# endpoint against these with fnmatch and requires every one of them to match (an endpoint
# with no partition is in ""): a writer in another vehicle's partition is refused.
criteria() {
  local kind=$1 vehicles=$2 t v parts="" plain=() command=()
  shift 2
  for t in "$@"; do
    if [[ $COMMAND_TOPICS == *" $t "* ]]; then command+=("$t"); else plain+=("$t"); fi
  done
  if ((${#plain[@]})); then
    echo "        <$kind>$(topics_xml "${plain[@]}")<partitions><partition></partition></partitions></$kind>"
  fi
  if ((${#command[@]})); then
    if [[ -z $vehicles ]]; then
      parts="<partition>$PREFIX*</partition>"
    else
      for v in $vehicles; do parts+="<partition>$PREFIX$v</partition>"; done
    fi
    echo "        <$kind>$(topics_xml "${command[@]}")<partitions>$parts</partitions></$kind>"
  fi
}

# permissions_xml SUBJECT NAME "PUBLISH TOPICS" "SUBSCRIBE TOPICS" ["VEHICLES" (publish)]
permissions_xml() {
  # shellcheck disable=SC2086
  cat <<EOF
<?xml version="1.0" encoding="utf-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$2">
      <subject_name>$1</subject_name>
      <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>
      <allow_rule>
        $DOMAINS
$(criteria publish "${5-}" $3)
$(criteria subscribe "" $4)
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
}

ALL="$T_STATE $T_ACTUATOR $T_FAULT $T_CONTROL $T_ACK $T_EVENT $T_STATUS"
role_publish() {
  case "$1" in
    suspd) echo "$T_STATE $T_ACK $T_EVENT $T_STATUS" ;;
    operator) echo "$T_FAULT $T_CONTROL" ;;
    controller) echo "$T_ACTUATOR" ;;
    viewer) echo "" ;;
  esac
}
role_subscribe() {
  case "$1" in
    suspd) echo "$T_FAULT $T_CONTROL $T_ACTUATOR $T_STATUS" ;;
    operator) echo "$ALL" ;;
    controller) echo "$T_STATE $T_ACK $T_STATUS" ;;
    viewer) echo "$T_STATE $T_ACK $T_EVENT $T_STATUS" ;;
  esac
}

# governance_xml DATA_KIND METADATA_KIND DISCOVERY_KIND
governance_xml() {
  cat <<EOF
<?xml version="1.0" encoding="utf-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      $DOMAINS
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>$3</discovery_protection_kind>
      <liveliness_protection_kind>$3</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>$([[ $3 == NONE ]] && echo false || echo true)</enable_discovery_protection>
          <enable_liveliness_protection>$([[ $3 == NONE ]] && echo false || echo true)</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$2</metadata_protection_kind>
          <data_protection_kind>$1</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
}

# --- the CAs, the governance documents ---
ca identity_ca "/O=suspftc/CN=suspftc identity CA"
ca permissions_ca "/O=suspftc/CN=suspftc permissions CA"
PCA="$dir/permissions_ca.pem"
PCA_KEY="$dir/permissions_ca.key.pem"
ICA="$dir/identity_ca.pem"
ICA_KEY="$dir/identity_ca.key.pem"
governance_xml ENCRYPT SIGN ENCRYPT >"$dir/governance.xml"
governance_xml SIGN SIGN SIGN >"$dir/governance-sign.xml"
governance_xml NONE NONE NONE >"$dir/governance-auth.xml"
for g in governance governance-sign governance-auth; do
  smime "$dir/$g.xml" "$dir/$g.p7s" "$PCA" "$PCA_KEY"
done

# identity NAME ROLE VEHICLES [PUBLISH] [SUBSCRIBE]: DIR/identities/NAME (VEHICLES: ids
# separated by commas, "" every vehicle)
identity() {
  local d="$dir/identities/$1" v subject
  v=$(vehicle_list "$3" "$1")
  subject="/O=suspftc/OU=$2/CN=$1"
  [[ -n $v ]] && subject+="/description=$v"
  mkdir -p "$d"
  key "$d/key.pem"
  # Kept with its key, unless a CA is new or it is not the role (or the vehicles) asked for now.
  if ((made || ca_made)) || [[ ! -s $d/cert.pem ]] ||
    [[ $(subject_of "$d/cert.pem") != "${v:+description=$v,}CN=$1,OU=$2,O=suspftc" ]]; then
    cert "$d/key.pem" "$subject" "$ICA" "$ICA_KEY" "$d/cert.pem"
  fi
  echo "$2" >"$d/role"
  if [[ -n $v ]]; then tr ' ' '\n' <<<"$v" >"$d/vehicles"; else echo all >"$d/vehicles"; fi
  permissions_xml "$(subject_of "$d/cert.pem")" "$1" "${4-$(role_publish "$2")}" \
    "${5-$(role_subscribe "$2")}" "$v" >"$d/permissions.xml"
  smime "$d/permissions.xml" "$d/permissions.p7s" "$PCA" "$PCA_KEY"
}

for a in "${identities[@]}"; do
  IFS=: read -r n r v <<<"$a"
  identity "$n" "$r" "$v"
done

if ((test_material)); then
  identity rogue viewer "" "$T_FAULT $T_CONTROL $T_ACTUATOR" "$ALL"

  # attack_dir NAME: the layout of DIR for an attacker; the caller fills it.
  attack_dir() {
    local a="$dir/attack/$1"
    rm -rf "$a"
    mkdir -p "$a/identities"
    cp "$ICA" "$a/identity_ca.pem"
    echo "$a"
  }
  grant_all() { permissions_xml "$1" "$2" "$ALL" "$ALL"; }

  # CVE-2023-24011: permissions (and a governance) signed by the viewer's own identity
  # certificate; the identity CA serves it as its permissions CA, so its own checks pass.
  a=$(attack_dir cve)
  mkdir -p "$a/identities/viewer"
  cp "$dir/identities/viewer/cert.pem" "$dir/identities/viewer/key.pem" "$a/identities/viewer/"
  cp "$ICA" "$a/permissions_ca.pem"
  smime "$dir/governance.xml" "$a/governance.p7s" "$a/identities/viewer/cert.pem" "$a/identities/viewer/key.pem"
  grant_all "$(subject_of "$a/identities/viewer/cert.pem")" viewer >"$a/identities/viewer/permissions.xml"
  smime "$a/identities/viewer/permissions.xml" "$a/identities/viewer/permissions.p7s" \
    "$a/identities/viewer/cert.pem" "$a/identities/viewer/key.pem"

  # Permissions and governance from another CA, which this participant trusts instead.
  a=$(attack_dir wrong_ca)
  mkdir -p "$a/identities/viewer"
  cp "$dir/identities/viewer/cert.pem" "$dir/identities/viewer/key.pem" "$a/identities/viewer/"
  key "$dir/attack/wrong_ca.key.pem"
  openssl req -x509 -new -key "$dir/attack/wrong_ca.key.pem" -subj "/O=suspftc/CN=suspftc permissions CA" \
    -days "$days" -sha256 -addext basicConstraints=critical,CA:TRUE -out "$a/permissions_ca.pem"
  smime "$dir/governance.xml" "$a/governance.p7s" "$a/permissions_ca.pem" "$dir/attack/wrong_ca.key.pem"
  grant_all "$(subject_of "$a/identities/viewer/cert.pem")" viewer >"$a/identities/viewer/permissions.xml"
  smime "$a/identities/viewer/permissions.xml" "$a/identities/viewer/permissions.p7s" \
    "$a/permissions_ca.pem" "$dir/attack/wrong_ca.key.pem"

  # CVE-2023-24011 itself: ONE CA for identities and permissions (never do this). A full layout
  # (suspd, operator, viewer) and identities/viewer/forged.p7s: permissions granting
  # everything, signed with the viewer's own identity certificate.
  a=$(attack_dir single_ca)
  saved=("$dir" "$ICA" "$ICA_KEY" "$PCA" "$PCA_KEY" "$ca_made")
  key "$dir/attack/single_ca.key.pem"
  openssl req -x509 -new -key "$dir/attack/single_ca.key.pem" -subj "/O=suspftc/CN=suspftc single CA" \
    -days "$days" -sha256 -addext basicConstraints=critical,CA:TRUE -out "$a/identity_ca.pem"
  cp "$a/identity_ca.pem" "$a/permissions_ca.pem"
  ICA="$a/identity_ca.pem" ICA_KEY="$dir/attack/single_ca.key.pem"
  PCA="$ICA" PCA_KEY="$ICA_KEY"
  smime "$dir/governance.xml" "$a/governance.p7s" "$PCA" "$PCA_KEY"
  dir="$a" ca_made=1
  for i in suspd:suspd operator:operator viewer:viewer; do identity "${i%%:*}" "${i#*:}" ""; done
  grant_all "$(subject_of "$a/identities/viewer/cert.pem")" viewer >"$a/identities/viewer/forged.xml"
  smime "$a/identities/viewer/forged.xml" "$a/identities/viewer/forged.p7s" \
    "$a/identities/viewer/cert.pem" "$a/identities/viewer/key.pem"
  dir=${saved[0]} ICA=${saved[1]} ICA_KEY=${saved[2]} PCA=${saved[3]} PCA_KEY=${saved[4]}
  ca_made=${saved[5]}

  # An operator whose certificate, from the real identity CA, expired in 2021.
  a=$(attack_dir expired)
  mkdir -p "$a/identities/expired"
  cp "$PCA" "$a/permissions_ca.pem"
  cp "$dir/governance.p7s" "$a/governance.p7s"
  key "$dir/attack/expired.key.pem"
  cp "$dir/attack/expired.key.pem" "$a/identities/expired/key.pem"
  ca_dir=$(mktemp -d)
  touch "$ca_dir/index.txt"
  cat >"$ca_dir/ca.cnf" <<EOF
[ ca ]
default_ca = expired
[ expired ]
database = $ca_dir/index.txt
new_certs_dir = $ca_dir
serial = $ca_dir/serial
default_md = sha256
policy = any
unique_subject = no
[ any ]
commonName = supplied
organizationName = optional
organizationalUnitName = optional
EOF
  openssl rand -hex 8 >"$ca_dir/serial"
  openssl req -new -key "$a/identities/expired/key.pem" -subj "/O=suspftc/OU=operator/CN=expired" \
    -out "$ca_dir/csr.pem"
  openssl ca -batch -notext -preserveDN -config "$ca_dir/ca.cnf" -cert "$ICA" -keyfile "$ICA_KEY" \
    -in "$ca_dir/csr.pem" -out "$a/identities/expired/cert.pem" \
    -startdate 20200101000000Z -enddate 20210101000000Z 2>/dev/null
  rm -rf "$ca_dir"
  echo operator >"$a/identities/expired/role"
  permissions_xml "$(subject_of "$a/identities/expired/cert.pem")" expired \
    "$(role_publish operator)" "$(role_subscribe operator)" >"$a/identities/expired/permissions.xml"
  smime "$a/identities/expired/permissions.xml" "$a/identities/expired/permissions.p7s" "$PCA" "$PCA_KEY"
fi

names=()
for a in "${identities[@]}"; do
  IFS=: read -r n r v <<<"$a"
  names+=("$n ($r${v:+, vehicles $v})")
done
((test_material)) && names+=("rogue (viewer, over-broad permissions: tests only)")
echo "make-pki: $dir: identity CA, permissions CA, governance (encrypt, sign, auth);" \
  "identities: ${names[*]}"
