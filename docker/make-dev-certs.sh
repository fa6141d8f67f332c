#!/bin/sh
# make-dev-certs.sh DIR [UID:GID]: development TLS files and tokens for
# docker/compose.yaml, made at container start by its `certs` service (and by
# tests/deploy/manifests_test.py); nothing of it is committed. Files that
# exist already are kept, so a restart keeps the same CA and tokens:
#   ca.pem, ca.key        a CA (ECDSA P-256, 825 days)
#   server.pem, server.key pocketd's certificate, signed by the CA, for the
#                         names pocketd (the compose service), localhost and
#                         127.0.0.1
#   tokens                pocketd --auth-tokens: one random token for the
#                         client "example"
#   client.token          that token alone, for pocket --token-file
# With UID:GID the files are given to that user (pocketd's, 10001:10001 in the
# image); the keys and the tokens are readable by it only, except
# client.token, which the example client (another user) reads too.
# Development only: production certificates come from your CA (docs/deployment.md).
set -eu
dir=${1:?usage: make-dev-certs.sh DIR [UID:GID]}
owner=${2:-}
mkdir -p "$dir"
cd "$dir"
umask 077
key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1"; }
if [ ! -s ca.pem ] || [ ! -s ca.key ]; then
  key ca.key
  openssl req -x509 -new -key ca.key -out ca.pem -days 825 -subj "/CN=pocketing development CA" \
    -addext basicConstraints=critical,CA:TRUE -addext keyUsage=critical,keyCertSign,cRLSign
  rm -f server.pem server.key
fi
if [ ! -s server.pem ] || [ ! -s server.key ]; then
  key server.key
  openssl req -new -key server.key -out server.csr -subj "/CN=pocketd"
  printf 'subjectAltName=DNS:pocketd,DNS:localhost,IP:127.0.0.1\nextendedKeyUsage=serverAuth\n' \
    >server.ext
  openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out server.pem \
    -days 825 -extfile server.ext 2>/dev/null
  rm -f server.csr server.ext ca.srl
fi
if [ ! -s tokens ] || [ ! -s client.token ]; then
  token=$(openssl rand -hex 24)
  printf '# made by make-dev-certs.sh\n%s example\n' "$token" >tokens
  printf '%s\n' "$token" >client.token
fi
chmod 0644 ca.pem server.pem client.token
chmod 0600 ca.key server.key tokens
if [ -n "$owner" ]; then
  chown "$owner" ca.pem server.pem server.key tokens client.token
fi
echo "make-dev-certs.sh: $dir holds ca.pem, server.pem, server.key, tokens, client.token"
