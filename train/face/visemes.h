#pragma once
// The 18 viseme classes of the thesis's Table 6.1, as stored per frame in a dataset's
// /sequences/<id>/visemes: 0 sil, 1 AO+OY, 2 AA+AE+AY, 3 EH+EY, 4 IH+IY+EE+IX, 5 OH+OW,
// 6 AH+ER, 7 UW+AW+UH, 8 JH, 9 G+K+H, 10 L+N+T+D, 11 S+Z, 12 Sh+Ch+Zh, 13 TH+DH, 14 F+V,
// 15 M+B+P, 16 W, 17 R.
namespace mograd {

inline constexpr int kNumVisemes = 18;
inline constexpr int kVisemeSil = 0, kVisemeFV = 14, kVisemeMBP = 15;

}  // namespace mograd
