// Placeholder until the diagnostics land: computes nothing, so the driver can be built against
// the interface.
#include "chute/dem/diagnostics/diagnostics.hpp"

namespace chute::dem {
struct Diagnostics::Impl {
  std::size_t samples = 0;
};
Diagnostics::Diagnostics(const Scene&) : impl_(std::make_unique<Impl>()) {}
Diagnostics::~Diagnostics() = default;
Diagnostics::Diagnostics(Diagnostics&&) noexcept = default;
Diagnostics& Diagnostics::operator=(Diagnostics&&) noexcept = default;
bool Diagnostics::needs_records() const noexcept { return false; }
void Diagnostics::sample(const Simulation&, const StepTally&, const std::vector<ContactRecord>*) {
  ++impl_->samples;
}
std::size_t Diagnostics::sample_count() const noexcept { return impl_->samples; }
void Diagnostics::finalize(const Simulation&, runfile::RunSummary&) const {}
void Diagnostics::write_hdf5(long long) const {}
void Diagnostics::save(long long) const {}
void Diagnostics::load(long long) {}
} // namespace chute::dem
