#!/usr/bin/env bash
# The dependency rule of docs/architecture.md, checked on the sources and the
# built clients:
#
#   motion/  includes nothing of model/, train/, server/, client/, LibTorch
#            (<torch/...>, <ATen/...>, <c10/...>), gRPC, protobuf or HDF5;
#            its subfolders too, so the exporters (motion/export/) use
#            neither LibTorch nor gRPC; and motion/body/ (the SMPL-X body
#            model, which motion/export/ uses) nothing of motion/export/;
#   model/   nothing of train/, server/, client/, gRPC or HDF5;
#   train/   nothing of server/ or client/;
#   client/  nothing of model/, train/, server/ or LibTorch (motion/ and the
#            proto/ messages only);
#   server/  nothing of train/, client/ or LibTorch; and within it, by room:
#            grpc/ and http/ never include each other; core/, batching/ and
#            models/ no gRPC (grpcpp, server/grpc/) and no HTTP library
#            (Boost.Beast/Asio, cpp-httplib, server/http/); batching/ and
#            models/ no public protos (mugl/v1/) and nothing of core/;
#   mugl-client and mugl-loadgen need no libtorch or libc10 (readelf -d).
#
# Usage: dependency_rule_test.sh SOURCE_DIR [BINARY...]
#        dependency_rule_test.sh --self-test
# Prints every violation (file:line: the include, and the rule it breaks)
# and exits 1 if there is any.
set -euo pipefail

# check_includes ROOT: prints the violations under ROOT; returns 1 if any.
check_includes() {
  local root=$1 status=0
  # folder | what its files must not include (an extended regex matched
  # against the text between the include's quotes or brackets)
  local rules=(
    'motion|^(model|train|server|client)/|^(torch|ATen|c10)/|^grpc|^google/protobuf/|^mugl/v1/|^hdf5|^H5'
    'motion/body|^motion/export/'
    'model|^(train|server|client)/|^grpc|^google/protobuf/|^mugl/v1/|^hdf5|^H5'
    'train|^(server|client)/'
    'client|^(model|train|server)/|^(torch|ATen|c10)/'
    'server|^(train|client)/|^(torch|ATen|c10)/|^httplib'
    'server/grpc|^server/http/|^boost/'
    'server/http|^server/grpc/|^grpcpp|^grpc/'
    'server/core|^grpcpp|^grpc/|^server/(grpc|http)/|^boost/|^httplib'
    'server/batching|^grpcpp|^grpc/|^server/(grpc|http|core)/|^boost/|^httplib|^mugl/v1/'
    'server/models|^grpcpp|^grpc/|^server/(grpc|http|core|batching)/|^boost/|^httplib|^mugl/v1/'
  )
  local rule folder banned file line number included
  for rule in "${rules[@]}"; do
    folder=${rule%%|*}
    banned=${rule#*|}
    [ -d "$root/$folder" ] || continue
    while IFS= read -r file; do
      number=0
      while IFS= read -r line; do
        number=$((number + 1))
        [[ $line =~ ^[[:space:]]*#[[:space:]]*include[[:space:]]*[\"\<]([^\"\>]+)[\"\>] ]] || continue
        included=${BASH_REMATCH[1]}
        if [[ $included =~ $banned ]]; then
          echo "${file#"$root"/}:$number: includes <$included>, which $folder/ may not use"
          status=1
        fi
      done < "$file"
    done < <(find "$root/$folder" -type f \( -name '*.h' -o -name '*.cc' \) \
               -not -path '*/node_modules/*' | sort)
  done
  return $status
}

# check_binary FILE: prints an error and returns 1 if FILE needs LibTorch.
check_binary() {
  local binary=$1
  if [ ! -f "$binary" ]; then
    echo "$binary: not built"
    return 1
  fi
  local needed
  needed=$(readelf -d "$binary" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
  if [ -z "$needed" ]; then
    echo "$binary: readelf -d shows no NEEDED entries"
    return 1
  fi
  if grep -E '^lib(torch|c10)' <<< "$needed"; then
    echo "$(basename "$binary") links LibTorch (above); clients may use motion/ and proto/ only"
    return 1
  fi
  return 0
}

# A small tree with one violation of each kind must be refused with the
# file and line named, and the same tree without them accepted. Folders are
# checked with their subfolders (motion/export/ keeps the motion/ rule).
self_test() {
  local tree
  tree=$(mktemp -d)
  trap 'rm -rf "$tree"' RETURN
  mkdir -p "$tree"/{motion/export,motion/body,model,train,server/{core,grpc,http,batching,models},client/cli}
  printf '#include "motion/rotation.h"\n#include <vector>\n' > "$tree/motion/ok.h"
  printf '#include "motion/ok.h"\n#include <nlohmann/json.hpp>\n' > "$tree/motion/export/ok.cc"
  printf '#include "motion/ok.h"\n' > "$tree/motion/body/ok.h"
  printf '#include "motion/body/ok.h"\n' > "$tree/motion/export/body_ok.cc"
  printf '#include "motion/ok.h"\n#include <torch/torch.h>\n' > "$tree/model/ok.cc"
  printf '#include "model/ok.h"\n' > "$tree/train/ok.cc"
  printf '#include "model/generator.h"\n' > "$tree/server/ok.cc"
  printf '#include "server/core/generate_call.h"\n#include <grpcpp/grpcpp.h>\n' > "$tree/server/grpc/ok.cc"
  printf '#include "server/core/generate_call.h"\n#include <boost/beast/http.hpp>\n' > "$tree/server/http/ok.cc"
  printf '#include "server/batching/scheduler.h"\n#include "mugl/v1/motion.pb.h"\n' > "$tree/server/core/ok.cc"
  printf '#include "server/models/loaded_model.h"\n' > "$tree/server/batching/ok.cc"
  printf '#include "motion/ok.h"\n#include "mugl/v1/motion.pb.h"\n' > "$tree/client/cli/ok.cc"
  if ! check_includes "$tree" > /dev/null; then
    echo "self-test: a tree that keeps the rule was refused"
    return 1
  fi
  printf '// x\n#include "model/generator.h"\n' > "$tree/motion/bad.h"
  printf '#include <ATen/ATen.h>\n' > "$tree/client/cli/bad.cc"
  printf '  #  include "train/trainer.h"\n' > "$tree/server/bad.cc"
  printf '#include "server/ops/log.h"\n' > "$tree/model/bad.cc"
  printf '#include "motion/ok.h"\n#include <grpcpp/grpcpp.h>\n' > "$tree/motion/export/bad.cc"
  printf '#include "motion/export/gltf_writer.h"\n' > "$tree/motion/body/bad.cc"
  printf '#include "server/http/http_server.h"\n' > "$tree/server/grpc/bad.cc"
  printf '#include "server/grpc/generate_reactor.h"\n' > "$tree/server/http/bad.cc"
  printf '#include <grpcpp/grpcpp.h>\n' > "$tree/server/core/bad.cc"
  printf '#include "mugl/v1/motion.pb.h"\n' > "$tree/server/batching/bad.cc"
  printf '#include <boost/beast/http.hpp>\n' > "$tree/server/models/bad.h"
  local out
  if out=$(check_includes "$tree"); then
    echo "self-test: broken includes were not found"
    return 1
  fi
  local want
  for want in "motion/bad.h:2: includes <model/generator.h>" \
              "client/cli/bad.cc:1: includes <ATen/ATen.h>" \
              "server/bad.cc:1: includes <train/trainer.h>" \
              "model/bad.cc:1: includes <server/ops/log.h>" \
              "motion/export/bad.cc:2: includes <grpcpp/grpcpp.h>" \
              "motion/body/bad.cc:1: includes <motion/export/gltf_writer.h>" \
              "server/grpc/bad.cc:1: includes <server/http/http_server.h>" \
              "server/http/bad.cc:1: includes <server/grpc/generate_reactor.h>" \
              "server/core/bad.cc:1: includes <grpcpp/grpcpp.h>" \
              "server/batching/bad.cc:1: includes <mugl/v1/motion.pb.h>" \
              "server/models/bad.h:1: includes <boost/beast/http.hpp>"; do
    if ! grep -qF "$want" <<< "$out"; then
      echo "self-test: missing '$want' in:"
      echo "$out"
      return 1
    fi
  done
  if check_binary /bin/true > /dev/null 2>&1 && [ -n "$(readelf -d /bin/true | grep NEEDED)" ]; then
    :  # a binary without LibTorch passes
  else
    echo "self-test: /bin/true was refused"
    return 1
  fi
  echo "self-test: ok"
}

if [ "${1:-}" = "--self-test" ]; then
  self_test
  exit
fi
if [ $# -lt 1 ]; then
  echo "usage: $0 SOURCE_DIR [BINARY...] | --self-test" >&2
  exit 2
fi
source_dir=$1
shift
failed=0
check_includes "$source_dir" || failed=1
for binary in "$@"; do
  check_binary "$binary" || failed=1
done
if [ $failed -ne 0 ]; then
  echo "dependency rule broken (docs/architecture.md, \"Folders and the dependency rule\")"
  exit 1
fi
echo "dependency rule kept: $(find "$source_dir"/{motion,model,train,server,client} -name '*.h' -o -name '*.cc' | grep -vc node_modules) files, $# binaries"
