; ModuleID = 'kernel'
source_filename = "kernel"
target datalayout = "e-m:e-p270:32:32-p271:32:32-p272:64:64-i64:64-f80:128-n8:16:32:64-S128"
target triple = "x86_64-pc-linux-gnu"

%0 = type { %struct.RuntimeContext.56*, void (%struct.RuntimeContext.56*, i8*)*, void (%struct.RuntimeContext.56*, i8*, i32)*, void (%struct.RuntimeContext.56*, i8*)*, i64, i32, i32, i32, i32 }
%struct.RuntimeContext.56 = type { i8*, %struct.LLVMRuntime.55*, i32, i64* }
%struct.LLVMRuntime.55 = type { %struct.PreallocatedMemoryChunk.50, %struct.PreallocatedMemoryChunk.50, i8* (i8*, i64, i64)*, void (i8*)*, void (i8*, ...)*, i32 (i8*, i64, i8*, %struct.__va_list_tag.51*)*, i8*, [512 x i8*], [512 x i64], i8*, void (i8*, i32, i32, i8*, void (i8*, i32, i32)*)*, [1024 x %struct.ListManager.52*], [1024 x %struct.NodeManager.53*], [1024 x i8*], i8*, %struct.RandState.54*, i8*, void (i8*, i8*)*, void (i8*)*, [2048 x i8], [32 x i64], i32, i64, i8*, i32, i32, i64 }
%struct.PreallocatedMemoryChunk.50 = type { i8*, i8*, i64 }
%struct.__va_list_tag.51 = type { i32, i32, i8*, i8* }
%struct.ListManager.52 = type { [131072 x i8*], i64, i64, i32, i32, i32, %struct.LLVMRuntime.55* }
%struct.NodeManager.53 = type <{ %struct.LLVMRuntime.55*, i32, i32, i32, i32, %struct.ListManager.52*, %struct.ListManager.52*, %struct.ListManager.52*, i32, [4 x i8] }>
%struct.RandState.54 = type { i32, i32, i32, i32, i32 }

; Function Attrs: mustprogress nofree norecurse nosync nounwind willreturn
define void @ext_arr_to_ndarray_c24_3_kernel_0_serial(%struct.RuntimeContext.56* nocapture readonly %context) local_unnamed_addr #0 {
entry:
  %0 = bitcast %struct.RuntimeContext.56* %context to { { { i32 }, double* }, { { i32 }, double* } }**
  %1 = load { { { i32 }, double* }, { { i32 }, double* } }*, { { { i32 }, double* }, { { i32 }, double* } }** %0, align 8
  %2 = getelementptr { { { i32 }, double* }, { { i32 }, double* } }, { { { i32 }, double* }, { { i32 }, double* } }* %1, i64 0, i32 1, i32 0, i32 0
  %3 = load i32, i32* %2, align 4
  %4 = getelementptr inbounds %struct.RuntimeContext.56, %struct.RuntimeContext.56* %context, i64 0, i32 1
  %5 = load %struct.LLVMRuntime.55*, %struct.LLVMRuntime.55** %4, align 8
  %6 = getelementptr inbounds %struct.LLVMRuntime.55, %struct.LLVMRuntime.55* %5, i64 0, i32 14
  %7 = bitcast i8** %6 to i32**
  %8 = load i32*, i32** %7, align 8
  store i32 %3, i32* %8, align 4
  ret void
}

; Function Attrs: nounwind
define void @ext_arr_to_ndarray_c24_3_kernel_1_range_for(%struct.RuntimeContext.56* %context) local_unnamed_addr #1 {
entry:
  %0 = alloca %0, align 8
  %1 = bitcast %0* %0 to i8*
  call void @llvm.lifetime.start.p0i8(i64 56, i8* nonnull %1)
  %2 = getelementptr inbounds %0, %0* %0, i64 0, i32 1
  %3 = getelementptr inbounds %0, %0* %0, i64 0, i32 4
  %4 = getelementptr inbounds %0, %0* %0, i64 0, i32 0
  store %struct.RuntimeContext.56* %context, %struct.RuntimeContext.56** %4, align 8
  store void (%struct.RuntimeContext.56*, i8*)* null, void (%struct.RuntimeContext.56*, i8*)** %2, align 8
  store i64 1, i64* %3, align 8
  %5 = getelementptr inbounds %0, %0* %0, i64 0, i32 2
  store void (%struct.RuntimeContext.56*, i8*, i32)* @function_body, void (%struct.RuntimeContext.56*, i8*, i32)** %5, align 8
  %6 = getelementptr inbounds %0, %0* %0, i64 0, i32 3
  store void (%struct.RuntimeContext.56*, i8*)* null, void (%struct.RuntimeContext.56*, i8*)** %6, align 8
  %7 = getelementptr inbounds %0, %0* %0, i64 0, i32 5
  %8 = bitcast i32* %7 to <4 x i32>*
  store <4 x i32> <i32 0, i32 1, i32 1, i32 1>, <4 x i32>* %8, align 8
  %9 = getelementptr inbounds %struct.RuntimeContext.56, %struct.RuntimeContext.56* %context, i64 0, i32 1
  %10 = load %struct.LLVMRuntime.55*, %struct.LLVMRuntime.55** %9, align 8
  %11 = getelementptr inbounds %struct.LLVMRuntime.55, %struct.LLVMRuntime.55* %10, i64 0, i32 10
  %12 = load void (i8*, i32, i32, i8*, void (i8*, i32, i32)*)*, void (i8*, i32, i32, i8*, void (i8*, i32, i32)*)** %11, align 8
  %13 = getelementptr inbounds %struct.LLVMRuntime.55, %struct.LLVMRuntime.55* %10, i64 0, i32 9
  %14 = load i8*, i8** %13, align 8
  call void %12(i8* noundef %14, i32 noundef 1, i32 noundef 1, i8* noundef nonnull %1, void (i8*, i32, i32)* noundef nonnull @cpu_parallel_range_for_task) #1
  call void @llvm.lifetime.end.p0i8(i64 56, i8* nonnull %1)
  ret void
}

; Function Attrs: nofree nosync nounwind
define internal void @function_body(%struct.RuntimeContext.56* nocapture readonly %0, i8* nocapture readnone %1, i32 %2) #2 {
allocs:
  %3 = getelementptr inbounds %struct.RuntimeContext.56, %struct.RuntimeContext.56* %0, i64 0, i32 1
  %4 = load %struct.LLVMRuntime.55*, %struct.LLVMRuntime.55** %3, align 8
  %5 = getelementptr inbounds %struct.LLVMRuntime.55, %struct.LLVMRuntime.55* %4, i64 0, i32 14
  %6 = bitcast i8** %5 to i32**
  %7 = load i32*, i32** %6, align 8
  %8 = load i32, i32* %7, align 4
  %9 = tail call i32 @llvm.smax.i32(i32 %8, i32 512)
  %10 = mul i32 %9, %2
  %11 = add i32 %10, %9
  %12 = tail call i32 @llvm.smin.i32(i32 %8, i32 %11)
  %13 = icmp sgt i32 %12, %10
  br i1 %13, label %for_loop_body.lr.ph, label %after_for

for_loop_body.lr.ph:                              ; preds = %allocs
  %14 = bitcast %struct.RuntimeContext.56* %0 to { { { i32 }, double* }, { { i32 }, double* } }**
  %15 = load { { { i32 }, double* }, { { i32 }, double* } }*, { { { i32 }, double* }, { { i32 }, double* } }** %14, align 8
  %16 = getelementptr { { { i32 }, double* }, { { i32 }, double* } }, { { { i32 }, double* }, { { i32 }, double* } }* %15, i64 0, i32 0, i32 1
  %17 = getelementptr { { { i32 }, double* }, { { i32 }, double* } }, { { { i32 }, double* }, { { i32 }, double* } }* %15, i64 0, i32 1, i32 1
  %18 = sub i32 %12, %10
  %19 = xor i32 %10, -1
  %20 = add i32 %12, %19
  %xtraiter = and i32 %18, 7
  %lcmp.mod.not = icmp eq i32 %xtraiter, 0
  br i1 %lcmp.mod.not, label %for_loop_body.prol.loopexit, label %for_loop_body.prol.preheader

for_loop_body.prol.preheader:                     ; preds = %for_loop_body.lr.ph
  %21 = sub i32 0, %xtraiter
  br label %for_loop_body.prol

for_loop_body.prol:                               ; preds = %for_loop_body.prol.preheader, %for_loop_body.prol
  %lsr.iv = phi i32 [ %21, %for_loop_body.prol.preheader ], [ %lsr.iv.next, %for_loop_body.prol ]
  %.04.prol = phi i32 [ %30, %for_loop_body.prol ], [ %10, %for_loop_body.prol.preheader ]
  %22 = load i32, i32* %7, align 4
  %23 = srem i32 %.04.prol, %22
  %24 = load double*, double** %16, align 8
  %25 = sext i32 %23 to i64
  %26 = getelementptr double, double* %24, i64 %25
  %27 = load double, double* %26, align 8
  %28 = load double*, double** %17, align 8
  %29 = getelementptr double, double* %28, i64 %25
  store double %27, double* %29, align 8
  %30 = add i32 %.04.prol, 1
  %lsr.iv.next = add nsw i32 %lsr.iv, 1
  %prol.iter.cmp.not = icmp eq i32 %lsr.iv.next, 0
  br i1 %prol.iter.cmp.not, label %for_loop_body.prol.loopexit.loopexit, label %for_loop_body.prol, !llvm.loop !6

for_loop_body.prol.loopexit.loopexit:             ; preds = %for_loop_body.prol
  br label %for_loop_body.prol.loopexit

for_loop_body.prol.loopexit:                      ; preds = %for_loop_body.prol.loopexit.loopexit, %for_loop_body.lr.ph
  %.04.unr = phi i32 [ %10, %for_loop_body.lr.ph ], [ %30, %for_loop_body.prol.loopexit.loopexit ]
  %31 = icmp ult i32 %20, 7
  br i1 %31, label %after_for, label %for_loop_body.preheader

for_loop_body.preheader:                          ; preds = %for_loop_body.prol.loopexit
  br label %for_loop_body

for_loop_body:                                    ; preds = %for_loop_body.preheader, %for_loop_body
  %.04 = phi i32 [ %103, %for_loop_body ], [ %.04.unr, %for_loop_body.preheader ]
  %32 = load i32, i32* %7, align 4
  %33 = srem i32 %.04, %32
  %34 = load double*, double** %16, align 8
  %35 = sext i32 %33 to i64
  %36 = getelementptr double, double* %34, i64 %35
  %37 = load double, double* %36, align 8
  %38 = load double*, double** %17, align 8
  %39 = getelementptr double, double* %38, i64 %35
  store double %37, double* %39, align 8
  %40 = load i32, i32* %7, align 4
  %41 = add i32 %.04, 1
  %42 = srem i32 %41, %40
  %43 = load double*, double** %16, align 8
  %44 = sext i32 %42 to i64
  %45 = getelementptr double, double* %43, i64 %44
  %46 = load double, double* %45, align 8
  %47 = load double*, double** %17, align 8
  %48 = getelementptr double, double* %47, i64 %44
  store double %46, double* %48, align 8
  %49 = load i32, i32* %7, align 4
  %50 = add i32 %41, 1
  %51 = srem i32 %50, %49
  %52 = load double*, double** %16, align 8
  %53 = sext i32 %51 to i64
  %54 = getelementptr double, double* %52, i64 %53
  %55 = load double, double* %54, align 8
  %56 = load double*, double** %17, align 8
  %57 = getelementptr double, double* %56, i64 %53
  store double %55, double* %57, align 8
  %58 = load i32, i32* %7, align 4
  %59 = add i32 %50, 1
  %60 = srem i32 %59, %58
  %61 = load double*, double** %16, align 8
  %62 = sext i32 %60 to i64
  %63 = getelementptr double, double* %61, i64 %62
  %64 = load double, double* %63, align 8
  %65 = load double*, double** %17, align 8
  %66 = getelementptr double, double* %65, i64 %62
  store double %64, double* %66, align 8
  %67 = load i32, i32* %7, align 4
  %68 = add i32 %59, 1
  %69 = srem i32 %68, %67
  %70 = load double*, double** %16, align 8
  %71 = sext i32 %69 to i64
  %72 = getelementptr double, double* %70, i64 %71
  %73 = load double, double* %72, align 8
  %74 = load double*, double** %17, align 8
  %75 = getelementptr double, double* %74, i64 %71
  store double %73, double* %75, align 8
  %76 = load i32, i32* %7, align 4
  %77 = add i32 %68, 1
  %78 = srem i32 %77, %76
  %79 = load double*, double** %16, align 8
  %80 = sext i32 %78 to i64
  %81 = getelementptr double, double* %79, i64 %80
  %82 = load double, double* %81, align 8
  %83 = load double*, double** %17, align 8
  %84 = getelementptr double, double* %83, i64 %80
  store double %82, double* %84, align 8
  %85 = load i32, i32* %7, align 4
  %86 = add i32 %77, 1
  %87 = srem i32 %86, %85
  %88 = load double*, double** %16, align 8
  %89 = sext i32 %87 to i64
  %90 = getelementptr double, double* %88, i64 %89
  %91 = load double, double* %90, align 8
  %92 = load double*, double** %17, align 8
  %93 = getelementptr double, double* %92, i64 %89
  store double %91, double* %93, align 8
  %94 = load i32, i32* %7, align 4
  %95 = add i32 %86, 1
  %96 = srem i32 %95, %94
  %97 = load double*, double** %16, align 8
  %98 = sext i32 %96 to i64
  %99 = getelementptr double, double* %97, i64 %98
  %100 = load double, double* %99, align 8
  %101 = load double*, double** %17, align 8
  %102 = getelementptr double, double* %101, i64 %98
  store double %100, double* %102, align 8
  %103 = add i32 %95, 1
  %exitcond.not.7 = icmp eq i32 %103, %12
  br i1 %exitcond.not.7, label %after_for.loopexit, label %for_loop_body

after_for.loopexit:                               ; preds = %for_loop_body
  br label %after_for

after_for:                                        ; preds = %after_for.loopexit, %for_loop_body.prol.loopexit, %allocs
  ret void
}

; Function Attrs: alwaysinline mustprogress nounwind uwtable
define internal void @cpu_parallel_range_for_task(i8* nocapture noundef readonly %0, i32 noundef %1, i32 noundef %2) #3 {
  %4 = alloca %struct.RuntimeContext.56, align 8
  %.sroa.0.0..sroa_cast = bitcast i8* %0 to %struct.RuntimeContext.56**
  %.sroa.0.0.copyload = load %struct.RuntimeContext.56*, %struct.RuntimeContext.56** %.sroa.0.0..sroa_cast, align 8
  %.sroa.4.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 8
  %.sroa.4.0..sroa_cast = bitcast i8* %.sroa.4.0..sroa_idx to void (%struct.RuntimeContext.56*, i8*)**
  %.sroa.4.0.copyload = load void (%struct.RuntimeContext.56*, i8*)*, void (%struct.RuntimeContext.56*, i8*)** %.sroa.4.0..sroa_cast, align 8
  %.sroa.5.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 16
  %.sroa.5.0..sroa_cast = bitcast i8* %.sroa.5.0..sroa_idx to void (%struct.RuntimeContext.56*, i8*, i32)**
  %.sroa.5.0.copyload = load void (%struct.RuntimeContext.56*, i8*, i32)*, void (%struct.RuntimeContext.56*, i8*, i32)** %.sroa.5.0..sroa_cast, align 8
  %.sroa.7.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 24
  %.sroa.7.0..sroa_cast = bitcast i8* %.sroa.7.0..sroa_idx to void (%struct.RuntimeContext.56*, i8*)**
  %.sroa.7.0.copyload = load void (%struct.RuntimeContext.56*, i8*)*, void (%struct.RuntimeContext.56*, i8*)** %.sroa.7.0..sroa_cast, align 8
  %.sroa.8.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 32
  %.sroa.8.0..sroa_cast = bitcast i8* %.sroa.8.0..sroa_idx to i64*
  %.sroa.8.0.copyload = load i64, i64* %.sroa.8.0..sroa_cast, align 8
  %.sroa.9.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 40
  %.sroa.9.0..sroa_cast = bitcast i8* %.sroa.9.0..sroa_idx to i32*
  %.sroa.9.0.copyload = load i32, i32* %.sroa.9.0..sroa_cast, align 8
  %.sroa.12.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 44
  %.sroa.12.0..sroa_cast = bitcast i8* %.sroa.12.0..sroa_idx to i32*
  %.sroa.12.0.copyload = load i32, i32* %.sroa.12.0..sroa_cast, align 4
  %.sroa.15.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 48
  %.sroa.15.0..sroa_cast = bitcast i8* %.sroa.15.0..sroa_idx to i32*
  %.sroa.15.0.copyload = load i32, i32* %.sroa.15.0..sroa_cast, align 8
  %.sroa.17.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 52
  %.sroa.17.0..sroa_cast = bitcast i8* %.sroa.17.0..sroa_idx to i32*
  %.sroa.17.0.copyload = load i32, i32* %.sroa.17.0..sroa_cast, align 4
  %5 = alloca i8, i64 %.sroa.8.0.copyload, align 8
  %.not = icmp eq void (%struct.RuntimeContext.56*, i8*)* %.sroa.4.0.copyload, null
  br i1 %.not, label %7, label %6

6:                                                ; preds = %3
  call void %.sroa.4.0.copyload(%struct.RuntimeContext.56* noundef %.sroa.0.0.copyload, i8* noundef nonnull %5) #1
  br label %7

7:                                                ; preds = %6, %3
  %8 = bitcast %struct.RuntimeContext.56* %.sroa.0.0.copyload to i8*
  %9 = bitcast %struct.RuntimeContext.56* %4 to i8*
  call void @llvm.memcpy.p0i8.p0i8.i64(i8* noundef nonnull align 8 dereferenceable(32) %9, i8* noundef nonnull align 8 dereferenceable(32) %8, i64 32, i1 false)
  %10 = getelementptr inbounds %struct.RuntimeContext.56, %struct.RuntimeContext.56* %4, i64 0, i32 2
  store i32 %1, i32* %10, align 8
  switch i32 %.sroa.17.0.copyload, label %.loopexit [
    i32 1, label %11
    i32 -1, label %19
  ]

11:                                               ; preds = %7
  %12 = mul nsw i32 %.sroa.15.0.copyload, %2
  %13 = add nsw i32 %12, %.sroa.9.0.copyload
  %14 = add nsw i32 %13, %.sroa.15.0.copyload
  %15 = call i32 @llvm.smin.i32(i32 %.sroa.12.0.copyload, i32 %14)
  %16 = icmp slt i32 %13, %15
  br i1 %16, label %.lr.ph.preheader, label %.loopexit

.lr.ph.preheader:                                 ; preds = %11
  br label %.lr.ph

.lr.ph:                                           ; preds = %.lr.ph.preheader, %.lr.ph
  %.02039 = phi i32 [ %17, %.lr.ph ], [ %13, %.lr.ph.preheader ]
  call void %.sroa.5.0.copyload(%struct.RuntimeContext.56* noundef nonnull %4, i8* noundef nonnull %5, i32 noundef %.02039) #1
  %17 = add nsw i32 %.02039, 1
  %18 = icmp slt i32 %17, %15
  br i1 %18, label %.lr.ph, label %.loopexit.loopexit, !llvm.loop !8

19:                                               ; preds = %7
  %20 = mul nsw i32 %.sroa.15.0.copyload, %2
  %21 = sub nsw i32 %.sroa.12.0.copyload, %20
  %22 = mul nsw i32 %21, %.sroa.15.0.copyload
  %23 = call i32 @llvm.smax.i32(i32 %.sroa.9.0.copyload, i32 %22)
  %.not25.not40 = icmp sgt i32 %21, %23
  br i1 %.not25.not40, label %.lr.ph42.preheader, label %.loopexit

.lr.ph42.preheader:                               ; preds = %19
  br label %.lr.ph42

.lr.ph42:                                         ; preds = %.lr.ph42.preheader, %.lr.ph42
  %.0.in41 = phi i32 [ %.0, %.lr.ph42 ], [ %21, %.lr.ph42.preheader ]
  %.0 = add nsw i32 %.0.in41, -1
  call void %.sroa.5.0.copyload(%struct.RuntimeContext.56* noundef nonnull %4, i8* noundef nonnull %5, i32 noundef %.0) #1
  %.not25.not = icmp sgt i32 %.0, %23
  br i1 %.not25.not, label %.lr.ph42, label %.loopexit.loopexit47, !llvm.loop !10

.loopexit.loopexit:                               ; preds = %.lr.ph
  br label %.loopexit

.loopexit.loopexit47:                             ; preds = %.lr.ph42
  br label %.loopexit

.loopexit:                                        ; preds = %.loopexit.loopexit47, %.loopexit.loopexit, %19, %11, %7
  %.not24 = icmp eq void (%struct.RuntimeContext.56*, i8*)* %.sroa.7.0.copyload, null
  br i1 %.not24, label %25, label %24

24:                                               ; preds = %.loopexit
  call void %.sroa.7.0.copyload(%struct.RuntimeContext.56* noundef %.sroa.0.0.copyload, i8* noundef nonnull %5) #1
  br label %25

25:                                               ; preds = %24, %.loopexit
  ret void
}

; Function Attrs: argmemonly mustprogress nocallback nofree nounwind willreturn
declare void @llvm.memcpy.p0i8.p0i8.i64(i8* noalias nocapture writeonly, i8* noalias nocapture readonly, i64, i1 immarg) #4

; Function Attrs: mustprogress nocallback nofree nosync nounwind readnone speculatable willreturn
declare i32 @llvm.smin.i32(i32, i32) #5

; Function Attrs: mustprogress nocallback nofree nosync nounwind readnone speculatable willreturn
declare i32 @llvm.smax.i32(i32, i32) #5

; Function Attrs: argmemonly nocallback nofree nosync nounwind willreturn
declare void @llvm.lifetime.start.p0i8(i64 immarg, i8* nocapture) #6

; Function Attrs: argmemonly nocallback nofree nosync nounwind willreturn
declare void @llvm.lifetime.end.p0i8(i64 immarg, i8* nocapture) #6

attributes #0 = { mustprogress nofree norecurse nosync nounwind willreturn }
attributes #1 = { nounwind }
attributes #2 = { nofree nosync nounwind }
attributes #3 = { alwaysinline mustprogress nounwind uwtable "frame-pointer"="all" "min-legal-vector-width"="0" "no-trapping-math"="true" "stack-protector-buffer-size"="8" "target-cpu"="x86-64" "target-features"="+cx8,+fxsr,+mmx,+sse,+sse2,+x87" "tune-cpu"="generic" }
attributes #4 = { argmemonly mustprogress nocallback nofree nounwind willreturn }
attributes #5 = { mustprogress nocallback nofree nosync nounwind readnone speculatable willreturn }
attributes #6 = { argmemonly nocallback nofree nosync nounwind willreturn }

!llvm.ident = !{!0}
!llvm.module.flags = !{!1, !2, !3, !4, !5}

!0 = !{!"Ubuntu clang version 14.0.6"}
!1 = !{i32 1, !"wchar_size", i32 4}
!2 = !{i32 7, !"PIC Level", i32 2}
!3 = !{i32 7, !"PIE Level", i32 2}
!4 = !{i32 7, !"uwtable", i32 1}
!5 = !{i32 7, !"frame-pointer", i32 2}
!6 = distinct !{!6, !7}
!7 = !{!"llvm.loop.unroll.disable"}
!8 = distinct !{!8, !9}
!9 = !{!"llvm.loop.mustprogress"}
!10 = distinct !{!10, !9}
