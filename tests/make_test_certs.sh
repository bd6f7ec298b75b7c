#!/usr/bin/env bash
# Writes throwaway TLS material for the TLS tests into DIR (openssl, EC P-256):
#   ca.pem                    a CA
#   server.pem, server.key    a server certificate for 127.0.0.1 and localhost, by ca
#   client.pem, client.key    a client certificate, by ca
#   other_ca.pem              another CA
#   other_client.pem/.key     a client certificate by other_ca
#   elsewhere.pem/.key        a server certificate by ca for elsewhere.example only
#   renewed.pem/.key          a server certificate for 127.0.0.1 and localhost, by
#                             other_ca (a renewal a client can tell apart)
#   weak.pem/.key             a server certificate by ca with a 768-bit RSA key: it
#                             parses, but OpenSSL's TLS refuses it (security level)
#   server_chain.pem          server.pem followed by ca.pem
#   server_ec.key             server.key in OpenSSL's older "EC PRIVATE KEY" form
#   server_encrypted.key      server.key encrypted with the passphrase "secret"
#   corrupt.pem               a CERTIFICATE block that does not parse
#   not_pem.txt               a file that holds no PEM block
set -euo pipefail
dir="$1"
mkdir -p "$dir"
cd "$dir"
ec=(-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes)
make_ca() {  # name
  openssl req -x509 "${ec[@]}" -keyout "$1.key" -out "$1.pem" -days 2 \
    -subj "/CN=StyleMotion test $1" 2>/dev/null
}
make_leaf() {  # name ca extensions
  openssl req "${ec[@]}" -keyout "$1.key" -out "$1.csr" -subj "/CN=$1" 2>/dev/null
  printf '%s\n' "$3" >"$1.ext"
  openssl x509 -req -in "$1.csr" -CA "$2.pem" -CAkey "$2.key" -CAcreateserial \
    -out "$1.pem" -days 2 -extfile "$1.ext" 2>/dev/null
}
make_ca ca
make_ca other_ca
make_leaf server ca "subjectAltName=IP:127.0.0.1,DNS:localhost
extendedKeyUsage=serverAuth"
make_leaf client ca "extendedKeyUsage=clientAuth"
make_leaf other_client other_ca "extendedKeyUsage=clientAuth"
make_leaf elsewhere ca "subjectAltName=DNS:elsewhere.example
extendedKeyUsage=serverAuth"
make_leaf renewed other_ca "subjectAltName=IP:127.0.0.1,DNS:localhost
extendedKeyUsage=serverAuth"
openssl req -newkey rsa:768 -nodes -keyout weak.key -out weak.csr -subj "/CN=weak" 2>/dev/null
printf '%s\n' "subjectAltName=IP:127.0.0.1" >weak.ext
openssl x509 -req -in weak.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out weak.pem -days 2 \
  -extfile weak.ext 2>/dev/null
cat server.pem ca.pem >server_chain.pem
openssl ec -in server.key -out server_ec.key 2>/dev/null
openssl pkey -in server.key -aes256 -passout pass:secret -out server_encrypted.key
printf '%s\n' "-----BEGIN CERTIFICATE-----" "bm90IGEgY2VydGlmaWNhdGU=" \
  "-----END CERTIFICATE-----" >corrupt.pem
echo "no certificate here" >not_pem.txt
