#!/bin/bash
# make-certs.sh DIR [NAME...] — a private CA and certificates signed by it, for oldex's TLS
# (docs/security.md): enough for a lab, or for trying TLS and mutual TLS out.  Production
# sites usually have a CA of their own; use its certificates the same way.
#
# Writes into DIR (created):
#   ca.pem ca.key            the CA (keep ca.key offline)
#   server.pem server.key    the server's certificate, for every NAME (host names or IP
#                            addresses; default: localhost 127.0.0.1 ::1 and this host's name)
#   client.pem client.key    a client certificate (CN=oldex-client), for mutual TLS
#   With --test-extras, for the test suite: expired.pem/.key (a server certificate valid in
#   2020 only), other-ca.pem and untrusted.pem/.key (a server certificate from another CA),
#   wrong-name.pem/.key (a certificate for another host).
set -euo pipefail
if [[ $# -lt 1 || $1 == -h || $1 == --help ]]; then
  sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'
  exit $([[ $# -lt 1 ]] && echo 2 || echo 0)
fi
dir=$1
shift
extras=0
if [[ ${1:-} == --test-extras ]]; then
  extras=1
  shift
fi
names=("$@")
[[ ${#names[@]} -gt 0 ]] || names=(localhost 127.0.0.1 ::1 "$(hostname)")
mkdir -p "$dir"
cd "$dir"
umask 077

san() {
  local out="" n
  for n in "$@"; do
    if [[ $n =~ ^[0-9.]+$ || $n == *:* ]]; then out+="IP:$n,"; else out+="DNS:$n,"; fi
  done
  echo "${out%,}"
}

# sign NAME CN CA DAYS|START:END SAN EXTKEYUSAGE
sign() {
  local name=$1 cn=$2 ca=$3 validity=$4 alt=$5 usage=$6
  openssl req -new -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -subj "/CN=$cn" \
    -keyout "$name.key" -out "$name.csr" 2>/dev/null
  printf 'basicConstraints=CA:FALSE\nkeyUsage=digitalSignature,keyEncipherment\nextendedKeyUsage=%s\n' \
    "$usage" >"$name.ext"
  [[ -z $alt ]] || echo "subjectAltName=$alt" >>"$name.ext"
  if [[ $validity == *:* ]]; then
    # A fixed period (an expired certificate for the tests): `openssl ca` can set both dates.
    mkdir -p "$name.db"
    : >"$name.db/index.txt"
    printf '[ca]\ndefault_ca=d\n[d]\ndatabase=%s.db/index.txt\nnew_certs_dir=%s.db\nserial=%s.db/serial\ndefault_md=sha256\npolicy=p\nunique_subject=no\n[p]\ncommonName=supplied\n' \
      "$name" "$name" "$name" >"$name.cnf"
    openssl rand -hex 8 >"$name.db/serial"
    openssl ca -batch -config "$name.cnf" -cert "$ca.pem" -keyfile "$ca.key" -in "$name.csr" \
      -out "$name.pem" -notext -startdate "${validity%%:*}" -enddate "${validity##*:}" \
      -extfile "$name.ext" 2>/dev/null
    rm -rf "$name.db" "$name.cnf"
  else
    openssl x509 -req -in "$name.csr" -CA "$ca.pem" -CAkey "$ca.key" -CAcreateserial \
      -days "$validity" -sha256 -extfile "$name.ext" -out "$name.pem" 2>/dev/null
  fi
  rm -f "$name.csr" "$name.ext" "$ca.srl"
}

make_ca() {
  openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 3650 \
    -subj "/CN=$2" -keyout "$1.key" -out "$1.pem" \
    -addext basicConstraints=critical,CA:TRUE -addext keyUsage=critical,keyCertSign,cRLSign \
    2>/dev/null
}

make_ca ca "oldex CA"
sign server oldex-server ca 825 "$(san "${names[@]}")" serverAuth
sign client oldex-client ca 825 "" clientAuth
if [[ $extras == 1 ]]; then
  sign expired oldex-server ca 20200101000000Z:20200201000000Z "$(san "${names[@]}")" serverAuth
  sign wrong-name elsewhere ca 825 "DNS:elsewhere.example" serverAuth
  make_ca other-ca "another CA"
  sign untrusted oldex-server other-ca 825 "$(san "${names[@]}")" serverAuth
  rm -f other-ca.key
fi
chmod 644 ./*.pem
echo "certificates in $PWD: ca.pem, server.pem/.key (${names[*]}), client.pem/.key"
