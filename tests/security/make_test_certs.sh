#!/bin/sh
# make_test_certs.sh DIR: test certificates for pocketd's TLS tests, made
# with the openssl command (ECDSA P-256, so it takes well under a second):
#   ca.pem/ca.key             the CA of the server and of the good client
#   server.pem/server.key     localhost, 127.0.0.1 and ::1, signed by ca
#   client.pem/client.key     a client certificate signed by ca
#   other-ca.pem/other-ca.key another CA; other-client.pem/.key and
#                             other-server.pem/.key (localhost) signed by it
#   expired.pem/expired.key   a client certificate signed by ca that expired
#                             in 2020 (openssl ca -startdate/-enddate)
# Nothing here is a secret: the keys exist only for the test that made them.
set -eu
dir=$1
cd "$dir"
key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1" 2>/dev/null; }
ca() {  # ca NAME CN
  key "$1.key"
  openssl req -x509 -new -key "$1.key" -out "$1.pem" -days 30 -subj "/CN=$2" \
    -addext basicConstraints=critical,CA:TRUE -addext keyUsage=critical,keyCertSign,cRLSign
}
leaf() {  # leaf NAME CA CN EXTFILE
  key "$1.key"
  openssl req -new -key "$1.key" -out "$1.csr" -subj "/CN=$3"
  openssl x509 -req -in "$1.csr" -CA "$2.pem" -CAkey "$2.key" -CAcreateserial -out "$1.pem" \
    -days 30 -extfile "$4" 2>/dev/null
}
printf 'subjectAltName=DNS:localhost,IP:127.0.0.1,IP:::1\nextendedKeyUsage=serverAuth\n' >server.ext
printf 'extendedKeyUsage=clientAuth\n' >client.ext
ca ca "pocketing test CA"
ca other-ca "another CA"
leaf server ca localhost server.ext
leaf client ca frontend-1 client.ext
leaf other-client other-ca frontend-2 client.ext
leaf other-server other-ca localhost server.ext
# The expired certificate: `openssl x509` of OpenSSL 3.0 has no -not_before,
# `openssl ca` takes explicit dates.
key expired.key
openssl req -new -key expired.key -out expired.csr -subj "/CN=frontend-old"
: >index.txt
echo 1000 >serial
cat >ca.cnf <<CNF
[ ca ]
default_ca = test_ca
[ test_ca ]
database = index.txt
new_certs_dir = .
serial = serial
default_md = sha256
policy = policy_any
x509_extensions = client_ext
[ policy_any ]
commonName = supplied
[ client_ext ]
extendedKeyUsage = clientAuth
CNF
openssl ca -batch -config ca.cnf -cert ca.pem -keyfile ca.key -in expired.csr -out expired.pem \
  -startdate 20200101000000Z -enddate 20200102000000Z -notext 2>/dev/null
rm -f ./*.csr
