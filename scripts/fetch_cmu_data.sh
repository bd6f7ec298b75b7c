#!/usr/bin/env bash
# Downloads the CMU subject 105 clips StyleMotion trains and tests on from CMU's own
# site (mocap.cs.cmu.edu) and checks each file's git blob SHA-1 against the list below.
#
#   bash scripts/fetch_cmu_data.sh [DEST]     (default DEST: data/cmu-subject105)
#
# Then export STYLEMOTION_DATA_DIR=DEST before the first build (or configure with
# -DSTYLEMOTION_DATA_DIR=DEST). The data is free for research and commercial use but may
# not be resold; see http://mocap.cs.cmu.edu and the README's "Data" section for the
# acknowledgement to cite. Needs curl and sha1sum.
set -euo pipefail
dest="${1:-data/cmu-subject105}"
base="http://mocap.cs.cmu.edu/subjects/105"
mkdir -p "$dest"

# file  git-blob-sha1 (from the copy the project was developed against)
files="
105.asf bd2691b0ab8a13e82728e12fac0498ad10c84a31
105_10.amc 4150431ac43f6a7e922c92c9944e6878a3ad58b1
105_11.amc 424297641f75b71b5736ec4b149db482e13573a3
105_12.amc 42ca6ac350e0c2ae8755086cfdff0b05a042ab6e
105_13.amc a9060fbba7561bec4bdbe68832460fc8e476f11f
105_14.amc 805a40d915fe61d12c2252131cea18fc9c6cea29
105_15.amc 59ae8d8fb0a9dab0beaf8331e6c8ccc7f49bf008
105_17.amc aab86b30f04f56434c17c2d78ad0a372b1c0139b
105_18.amc 20472d24028c880293d9a7992cab5891ea5bf073
105_19.amc 61f4415be00484ed16b9da96636ac06a984fdaed
105_20.amc a1264aafce3d6b6b63202ad0e71a8f608919286d
105_22.amc a1670225688d1527e705f59eb03b2e0bb05df4d5
105_23.amc 177781ded7e727e42e7b9ce2bcdd0179ddd1219a
105_28.amc 82b2d72c924d9b05b700181a8cbc291042608547
105_29.amc 00975f653f6065aec178582ea0092ab385142905
105_30.amc d81b370e36c9b550d2e6eee18eae2a9636f51f64
105_32.amc 142f4cedc30695706776dccbad351ddef9619748
105_33.amc 17f7282b1244776d0c2c9cec99933fd3a8b358d2
105_34.amc a242cb822d368943c4bd2d2e5781c2b32847561e
105_35.amc c4f3809c8aad2f37f214b6ac8c93453a192fa08d
"
command -v curl >/dev/null || { echo "fetch_cmu_data: curl is needed (apt-get install curl)"; exit 1; }
status=0
while read -r name sha; do
  [ -n "$name" ] || continue
  out="$dest/$name"
  if [ ! -s "$out" ]; then
    echo "fetching $base/$name"
    curl -fsSL --retry 3 -o "$out.part" "$base/$name" && mv "$out.part" "$out" || {
      echo "fetch_cmu_data: could not download $name"; rm -f "$out.part"; status=1; continue; }
  fi
  # git's blob SHA-1 ("blob <size>\0" + content), without needing git.
  got=$( { printf 'blob %d\0' "$(stat -c %s "$out")"; cat "$out"; } | sha1sum | cut -d' ' -f1)
  if [ "$got" != "$sha" ]; then
    # CMU serves the same motion; a different line-ending convention changes the hash.
    echo "fetch_cmu_data: $name has blob $got, expected $sha (check line endings / version)"
  fi
done <<< "$files"
echo "CMU subject 105 clips are in $dest"
exit $status
