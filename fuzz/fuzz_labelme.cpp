// libFuzzer harness of the LabelMe JSON reader (reproject's hand labels): the first two
// bytes give the image size (1..64 x 1..64), the rest is the JSON. Seeded with
// samples/labelme/*.json (its size bytes chosen by scripts/fuzz).
#include "fuzz/fuzz_util.h"
#include "reproject/hand_label.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace bingrasp;
  if (size < 2) return 0;
  const int width = 1 + data[0] % 64, height = 1 + data[1] % 64;
  const std::string path = fuzz::WriteInput("label.json", data + 2, size - 2);
  fuzz::Expect("LabelMeImagePath", [&] { LabelMeImagePath(path); });
  fuzz::Expect("ReadLabelMe", [&] {
    const LabelSet set = ReadLabelMe(path, width, height);
    for (const Raster<uint8_t>* r : {&set.suction, &set.finger}) {
      if (r->empty()) continue;
      fuzz::Check(r->width == width && r->height == height, "label map has the image size");
      for (uint8_t v : r->data) fuzz::Check(v <= 2 || v == 255, "label classes 0, 1, 2, 255");
    }
  });
  return 0;
}
