// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "client/drawing.h"

#include "absl/strings/str_cat.h"

namespace pocketing::client {

const char* LengthUnitName(LengthUnit unit) { return unit == LengthUnit::kInch ? "in" : "mm"; }

std::vector<v1::GenerateToolpathRequest> RequestsForDrawing(
    const ImportedDrawing& drawing, const v1::GenerateToolpathRequest& settings, double tolerance) {
  std::vector<v1::GenerateToolpathRequest> requests;
  const bool several = drawing.pockets.size() > 1;
  for (size_t k = 0; k < drawing.pockets.size(); ++k) {
    v1::GenerateToolpathRequest request = settings;
    *request.mutable_pocket() = drawing.pockets[k];
    if (request.tolerance() == 0.0) request.set_tolerance(tolerance);
    if (several) request.set_label(absl::StrCat(settings.label(), "#", k + 1));
    requests.push_back(std::move(request));
  }
  return requests;
}

}  // namespace pocketing::client
