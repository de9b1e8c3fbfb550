#!/usr/bin/env bash
# An SROS2 keystore made with the openssl CLI, for machines without ROS 2's `ros2 security`:
# the same layout, file names and documents as sros2 writes them, so the two are
# interchangeable (a keystore either tool made loads in lander and in rcl).
#
#   keystore.sh create KEYSTORE              ros2 security create_keystore KEYSTORE
#   keystore.sh enclave KEYSTORE /NAME...    ros2 security create_enclave KEYSTORE /NAME
#                                            (an identity and allow-all permissions)
#   keystore.sh permissions KEYSTORE /NAME [--publish TOPIC]... [--subscribe TOPIC]...
#       replaces /NAME's permissions with exactly these DDS topics (as permissions documents
#       name them: rt/lander_*/state for a ROS topic, rq/NAMERequest and rr/NAMEReply for a
#       service), plus what every ROS node needs (ros_discovery_info, publishing rt/rosout,
#       rt/parameter_events both ways: sros2's node policies); e.g. a read-only watcher:
#       keystore.sh permissions ks /watcher --subscribe 'rt/lander_*/state'
#
# Domain ids come from ROS_DOMAIN_ID (default 0), as in sros2. Keys are EC prime256v1
# (DDS Security 9.3.1), certificates valid for 3650 days (LANDER_CERT_DAYS), documents
# S/MIME-signed (PKCS#7, detached, text) by the keystore's CA.
set -euo pipefail
# Topic names are globs for the documents, never for the shell.
set -f

die() { printf 'keystore.sh: %s\n' "$*" >&2; exit 2; }
usage() { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$0" >&2; exit 2; }
command -v openssl >/dev/null || die "needs the openssl CLI (Debian: apt-get install openssl)"
[ $# -ge 2 ] || usage
verb=$1 keystore=$2
shift 2
domain=${ROS_DOMAIN_ID:-0}
days=${LANDER_CERT_DAYS:-3650}

ca_cert="$keystore/public/ca.cert.pem"
ca_key="$keystore/private/ca.key.pem"

sign() { # sign IN.xml OUT.p7s: what sros2's create_smime_signed_file writes
    openssl smime -sign -text -md sha256 -in "$1" -out "$2" \
        -signer "$keystore/public/permissions_ca.cert.pem" \
        -inkey "$keystore/private/permissions_ca.key.pem"
}

check_keystore() {
    for f in public/permissions_ca.cert.pem public/identity_ca.cert.pem \
        private/permissions_ca.key.pem private/identity_ca.key.pem enclaves/governance.p7s; do
        [ -e "$keystore/$f" ] || die "$keystore is not a keystore (no $f): make it with 'keystore.sh create $keystore'"
    done
}

enclave_dir() { # the enclave's folder, as sros2 names it
    case $1 in
        /*) ;;
        *) die "an enclave name starts with /, as a ROS namespace does: got '$1'" ;;
    esac
    printf '%s/enclaves/%s' "$keystore" "${1#/}"
}

iso_date() { # an openssl date line's date, as sros2 writes the certificate's validity
    date -u -d "${1#*=}" +%Y-%m-%dT%H:%M:%S
}

# permissions NAME DIR PUBLISH SUBSCRIBE: the permissions document of an enclave (sros2's
# permissions.xsl output: one grant, the certificate's validity, default DENY).
permissions_xml() {
    local name=$1 dir=$2 publish=$3 subscribe=$4 topic
    local not_before not_after
    not_before=$(iso_date "$(openssl x509 -in "$dir/cert.pem" -noout -startdate)")
    not_after=$(iso_date "$(openssl x509 -in "$dir/cert.pem" -noout -enddate)")
    # rule KIND TOPICS: a publish or subscribe rule, none for no topics.
    rule() {
        [ -n "${2// /}" ] || return 0
        printf '        <%s>\n          <topics>\n' "$1"
        for topic in $2; do printf '            <topic>%s</topic>\n' "$topic"; done
        printf '          </topics>\n        </%s>\n' "$1"
    }
    cat <<EOF
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>CN=$name</subject_name>
      <validity>
        <not_before>$not_before</not_before>
        <not_after>$not_after</not_after>
      </validity>
EOF
    if [ -n "${publish// /}${subscribe// /}" ]; then
        printf '      <allow_rule>\n        <domains>\n          <id>%s</id>\n        </domains>\n' "$domain"
        rule publish "$publish"
        rule subscribe "$subscribe"
        printf '      </allow_rule>\n'
    fi
    cat <<EOF
      <allow_rule>
        <domains>
          <id>$domain</id>
        </domains>
        <publish>
          <topics>
            <topic>ros_discovery_info</topic>
          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>ros_discovery_info</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
}

# The wildcard policy sros2's create_enclave grants: every topic, service and action.
all_publish='rq/*/_action/cancel_goalRequest rq/*/_action/get_resultRequest rq/*/_action/send_goalRequest rq/*Request rr/*/_action/cancel_goalReply rr/*/_action/get_resultReply rr/*/_action/send_goalReply rt/*/_action/feedback rt/*/_action/status rr/*Reply rt/*'
all_subscribe=$all_publish

case $verb in
create)
    [ $# -eq 0 ] || usage
    if [ -e "$keystore/enclaves/governance.p7s" ]; then die "$keystore is a keystore already"; fi
    mkdir -p "$keystore/public" "$keystore/private" "$keystore/enclaves"
    if [ ! -e "$ca_key" ]; then
        openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$ca_key" 2>/dev/null
        openssl req -new -x509 -key "$ca_key" -sha256 -days "$days" -subj "/CN=sros2CA" \
            -addext "basicConstraints=critical,CA:TRUE,pathlen:1" -out "$ca_cert"
        for role in permissions_ca identity_ca; do
            ln -sf ca.cert.pem "$keystore/public/$role.cert.pem"
            ln -sf ca.key.pem "$keystore/private/$role.key.pem"
        done
    fi
    # sros2's default governance, as lxml writes it.
    cat >"$keystore/enclaves/governance.xml" <<EOF
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
    <domain_access_rules>
        <domain_rule>
            <domains>
              <id>$domain</id>
            </domains>
            <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
            <enable_join_access_control>true</enable_join_access_control>
            <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
            <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
            <rtps_protection_kind>SIGN</rtps_protection_kind>
            <topic_access_rules>
                <topic_rule>
                    <topic_expression>*</topic_expression>
                    <enable_discovery_protection>true</enable_discovery_protection>
                    <enable_liveliness_protection>true</enable_liveliness_protection>
                    <enable_read_access_control>true</enable_read_access_control>
                    <enable_write_access_control>true</enable_write_access_control>
                    <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
                    <data_protection_kind>ENCRYPT</data_protection_kind>
                </topic_rule>
            </topic_access_rules>
        </domain_rule>
    </domain_access_rules>
</dds>
EOF
    sign "$keystore/enclaves/governance.xml" "$keystore/enclaves/governance.p7s"
    ;;
enclave)
    [ $# -ge 1 ] || usage
    check_keystore
    for name in "$@"; do
        dir=$(enclave_dir "$name")
        mkdir -p "$dir"
        rel=$(realpath --relative-to="$dir" "$keystore")
        ln -sf "$rel/public/identity_ca.cert.pem" "$dir/identity_ca.cert.pem"
        ln -sf "$rel/public/permissions_ca.cert.pem" "$dir/permissions_ca.cert.pem"
        ln -sf "$rel/enclaves/governance.p7s" "$dir/governance.p7s"
        if [ ! -e "$dir/cert.pem" ] || [ ! -e "$dir/key.pem" ]; then
            openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$dir/key.pem" 2>/dev/null
            # The subject is CN=<enclave name>; openssl's -subj needs its slashes escaped.
            openssl req -new -key "$dir/key.pem" -subj "/CN=${name//\//\\/}" -out "$dir/cert.csr"
            openssl x509 -req -in "$dir/cert.csr" -CA "$keystore/public/identity_ca.cert.pem" \
                -CAkey "$keystore/private/identity_ca.key.pem" -set_serial "0x$(openssl rand -hex 16)" \
                -days "$days" -sha256 -extfile <(echo "basicConstraints=CA:FALSE") \
                -out "$dir/cert.pem" 2>/dev/null
            rm -f "$dir/cert.csr"
        fi
        permissions_xml "$name" "$dir" "$all_publish" "$all_subscribe" >"$dir/permissions.xml"
        sign "$dir/permissions.xml" "$dir/permissions.p7s"
    done
    ;;
permissions)
    [ $# -ge 1 ] || usage
    check_keystore
    name=$1
    shift
    dir=$(enclave_dir "$name")
    [ -e "$dir/cert.pem" ] || die "no enclave $name in $keystore: make it with 'keystore.sh enclave $keystore $name'"
    publish='' subscribe=''
    while [ $# -gt 0 ]; do
        [ $# -ge 2 ] || usage
        case $1 in
            --publish) publish="$publish $2" ;;
            --subscribe) subscribe="$subscribe $2" ;;
            *) usage ;;
        esac
        shift 2
    done
    # The topics are globs: written into the document as they are, never expanded here.
    permissions_xml "$name" "$dir" "$publish rt/rosout rt/parameter_events" \
        "$subscribe rt/parameter_events" >"$dir/permissions.xml"
    sign "$dir/permissions.xml" "$dir/permissions.p7s"
    ;;
*)
    usage
    ;;
esac
