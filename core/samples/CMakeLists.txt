# core/samples: the facial-part samples of a model (thesis §2.3.3, §2.6.4, §2.6.5): normalization
# of a part into its frontal view, alpha masks from contours, PCA features.
find_package(Eigen3 REQUIRED NO_MODULE)
thead_core_library(samples
  SOURCES src/PartNormalizer.cpp src/AlphaMask.cpp src/Pca.cpp
  PUBLIC_DEPS thead::base thead::geometry thead::model opencv_core
  PRIVATE_DEPS Eigen3::Eigen opencv_imgproc)
target_include_directories(thead_samples SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
