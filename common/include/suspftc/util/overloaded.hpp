#pragma once
// A visitor for std::visit from lambdas, one per alternative of a variant:
//   std::visit(Overloaded{[](const A&) { ... }, [](const B&) { ... }}, v);
namespace suspftc {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

}  // namespace suspftc
